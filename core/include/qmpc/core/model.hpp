#pragma once
// Augmented incremental model (2.5.12-2.5.15), controllability (2.5.16) decided in reference
// precision, and zero-order-hold discretisation of a continuous model.

#include <qmpc/core/problem.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <string>

namespace qmpc {

/// x(k+1) = A x(k) + B du(k), y(k) = C x(k), with x = [dxm; y]   (2.5.14-2.5.15)
template <class S>
struct augmented_model {
  matrix<S> A; // (n+q) x (n+q)
  matrix<S> B; // (n+q) x p
  matrix<S> C; // q x (n+q)
};

/// A = [Am 0; Cm Am I], B = [Bm; Cm Bm], C = [0 I]   (2.5.12-2.5.13)
template <class S>
augmented_model<S> augment(const plant_model& m) {
  const Eigen::Index n = m.states();
  const Eigen::Index p = m.inputs();
  const Eigen::Index q = m.outputs();
  const matrix<S> Am = m.Am.cast<S>();
  const matrix<S> Bm = m.Bm.cast<S>();
  const matrix<S> Cm = m.Cm.cast<S>();
  augmented_model<S> a;
  a.A = matrix<S>::Zero(n + q, n + q);
  a.A.topLeftCorner(n, n) = Am;
  a.A.bottomLeftCorner(q, n) = Cm * Am;
  a.A.bottomRightCorner(q, q) = matrix<S>::Identity(q, q);
  a.B = matrix<S>(n + q, p);
  a.B.topRows(n) = Bm;
  a.B.bottomRows(q) = Cm * Bm;
  a.C = matrix<S>::Zero(q, n + q);
  a.C.rightCols(q) = matrix<S>::Identity(q, q);
  return a;
}

/// Singular values at or below this fraction of the largest count as zero in rank decisions.
/// The model data are doubles, so structure below ~1e-16 relative is not in the data; 1e-10
/// leaves margin for the growth of A^k B over the horizon.
inline constexpr double rank_tolerance = 1e-10;

/// Rank of a matrix, decided in reference precision with rank_tolerance (relative).
inline Eigen::Index reference_rank(const matrix<reference>& X) {
  if (X.size() == 0) return 0;
  const Eigen::JacobiSVD<matrix<reference>> svd(X);
  const auto& s = svd.singularValues();
  if (s.size() == 0 || s(0) == 0) return 0;
  const reference threshold = s(0) * reference(rank_tolerance);
  Eigen::Index r = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > threshold) ++r;
  return r;
}

/// CO = [B, AB, ..., A^{N-1} B]   (2.5.16), built by recursion.
template <class S>
matrix<S> controllability_matrix(const matrix<S>& A, const matrix<S>& B) {
  const Eigen::Index N = A.rows();
  matrix<S> co(N, N * B.cols());
  matrix<S> block = B;
  for (Eigen::Index k = 0; k < N; ++k) {
    co.middleCols(k * B.cols(), B.cols()) = block;
    if (k + 1 < N) block = A * block;
  }
  return co;
}

struct controllability_report {
  Eigen::Index augmented_rank = 0; ///< rank of CO of (A, B)
  Eigen::Index augmented_size = 0; ///< n + q
  bool augmented_controllable = false;
  Eigen::Index plant_rank = 0; ///< rank of CO of (Am, Bm)
  bool plant_controllable = false;
  Eigen::Index zero_test_rank = 0; ///< rank of [Am - I, Bm; Cm, 0]
  bool no_zero_at_one = false;     ///< rank n + q: no transmission zero at z = 1
  /// Wang: augmented controllable <=> plant controllable and no zero at 1.
  [[nodiscard]] bool theorem_agrees() const {
    return augmented_controllable == (plant_controllable && no_zero_at_one);
  }
};

/// Controllability of the augmented pair and of the theorem's two conditions, all in reference
/// precision.
inline controllability_report check_controllability(const plant_model& m) {
  const Eigen::Index n = m.states();
  const Eigen::Index p = m.inputs();
  const Eigen::Index q = m.outputs();
  const augmented_model<reference> a = augment<reference>(m);
  controllability_report r;
  r.augmented_size = n + q;
  r.augmented_rank = reference_rank(controllability_matrix<reference>(a.A, a.B));
  r.augmented_controllable = r.augmented_rank == n + q;
  const matrix<reference> Am = m.Am.cast<reference>();
  const matrix<reference> Bm = m.Bm.cast<reference>();
  r.plant_rank = reference_rank(controllability_matrix<reference>(Am, Bm));
  r.plant_controllable = r.plant_rank == n;
  matrix<reference> z = matrix<reference>::Zero(n + q, n + p);
  z.topLeftCorner(n, n) = Am - matrix<reference>::Identity(n, n);
  z.topRightCorner(n, p) = Bm;
  z.bottomLeftCorner(q, n) = m.Cm.cast<reference>();
  r.zero_test_rank = reference_rank(z);
  r.no_zero_at_one = r.zero_test_rank == n + q;
  return r;
}

/// Throws setup_error unless the augmented model is controllable, saying which condition fails.
inline void require_controllable(const plant_model& m) {
  const controllability_report r = check_controllability(m);
  if (r.augmented_controllable) return;
  std::string why = "the augmented model is not controllable (rank " +
                    std::to_string(r.augmented_rank) + " of " + std::to_string(r.augmented_size) +
                    ", relative tolerance 1e-10)";
  if (!r.plant_controllable)
    why += "; (Am, Bm) is not controllable (rank " + std::to_string(r.plant_rank) + " of " +
           std::to_string(m.states()) + ")";
  if (!r.no_zero_at_one) why += "; the plant has a transmission zero at z = 1";
  throw setup_error("model", why);
}

/// Zero-order hold at sample time ts: exp([A B; 0 0] ts) = [Ad Bd; 0 I].
inline plant_model discretize_zoh(const plant_model& continuous, double ts) {
  const Eigen::Index n = continuous.states();
  const Eigen::Index p = continuous.inputs();
  matrix<double> big = matrix<double>::Zero(n + p, n + p);
  big.topLeftCorner(n, n) = continuous.Am * ts;
  big.topRightCorner(n, p) = continuous.Bm * ts;
  const matrix<double> e = big.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, p), continuous.Cm};
}

} // namespace qmpc
