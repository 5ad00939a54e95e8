#pragma once
// Augmented incremental model (2.5.12-2.5.15), controllability (2.5.16) decided in reference
// precision, and zero-order-hold discretisation of a continuous model.

// The functions that are not templates (rank decisions, the controllability check, ZOH) are
// compiled once, in core/src/model.cpp: their Eigen instantiations in 50 digits are heavy.
#include <qmpc/core/problem.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Dense>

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

/// The augmented state x(k) = [xm(k) - xm(k-1); Cm xm(k)]   (2.5.11)
template <class S>
vector<S> augmented_state(const plant_model& m, const vector<S>& xm, const vector<S>& xm_prev) {
  vector<S> x(m.states() + m.outputs());
  x.head(m.states()) = xm - xm_prev;
  x.tail(m.outputs()) = m.Cm.cast<S>() * xm;
  return x;
}

/// Singular values at or below this fraction of the largest count as zero in rank decisions.
/// The model data are doubles, so structure below ~1e-16 relative is not in the data; 1e-10
/// leaves margin for the growth of A^k B over the horizon.
inline constexpr double rank_tolerance = 1e-10;

/// Rank of a matrix, decided in reference precision with rank_tolerance (relative).
Eigen::Index reference_rank(const matrix<reference>& X);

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
controllability_report check_controllability(const plant_model& m);

/// Throws setup_error unless the augmented model is controllable, saying which condition fails.
void require_controllable(const plant_model& m);

/// Zero-order hold at sample time ts: exp([A B; 0 0] ts) = [Ad Bd; 0 I].
plant_model discretize_zoh(const plant_model& continuous, double ts);

} // namespace qmpc
