#include <qmpc/core/model.hpp>

#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <string>

namespace qmpc {

Eigen::Index reference_rank(const matrix<reference>& X) {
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

namespace {
/// rank of [B AB ... A^(n+q-1) B] of the augmented model: the decision of controllability
Eigen::Index augmented_rank(const plant_model& m) {
  const augmented_model<reference> a = augment<reference>(m);
  return reference_rank(controllability_matrix<reference>(a.A, a.B));
}
} // namespace

controllability_report check_controllability(const plant_model& m) {
  const Eigen::Index n = m.states();
  const Eigen::Index p = m.inputs();
  const Eigen::Index q = m.outputs();
  controllability_report r;
  r.augmented_size = n + q;
  r.augmented_rank = augmented_rank(m);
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

void require_controllable(const plant_model& m) {
  // the augmented rank decides; the theorem's two conditions only explain a refusal
  if (augmented_rank(m) == m.states() + m.outputs()) return;
  const controllability_report r = check_controllability(m);
  std::string why = "the augmented model is not controllable (rank " +
                    std::to_string(r.augmented_rank) + " of " + std::to_string(r.augmented_size) +
                    ", relative tolerance 1e-10)";
  if (!r.plant_controllable)
    why += "; (Am, Bm) is not controllable (rank " + std::to_string(r.plant_rank) + " of " +
           std::to_string(m.states()) + ")";
  if (!r.no_zero_at_one) why += "; the plant has a transmission zero at z = 1";
  throw setup_error("model", why);
}

plant_model discretize_zoh(const plant_model& continuous, double ts) {
  const Eigen::Index n = continuous.states();
  const Eigen::Index p = continuous.inputs();
  matrix<double> big = matrix<double>::Zero(n + p, n + p);
  big.topLeftCorner(n, n) = continuous.Am * ts;
  big.topRightCorner(n, p) = continuous.Bm * ts;
  const matrix<double> e = big.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, p), continuous.Cm};
}

} // namespace qmpc
