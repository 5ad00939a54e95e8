#include "support/problems.hpp"

#include <Eigen/Dense>

namespace qmpc::test {

/// Wang (2009) Example 1.2: a = 0.8, b = 0.1, c = 1, N_p = 10, N_c = 4.
mpc_problem wang_example_1_2(double rw) {
  mpc_problem pb;
  pb.model = {matrix<double>::Constant(1, 1, 0.8), matrix<double>::Constant(1, 1, 0.1),
              matrix<double>::Constant(1, 1, 1.0)};
  pb.prediction_horizon = 10;
  pb.control_horizon = 4;
  pb.input_rate_weight = vector<double>::Constant(1, rw);
  return pb;
}

/// The companion matrix of prod (z - pole_i): controllable from e_n, eigenvalues the poles.
matrix<double> companion_matrix(const vector<double>& poles) {
  const auto n = static_cast<int>(poles.size());
  vector<double> coeff = vector<double>::Zero(n + 1); // monic, highest power first
  coeff(0) = 1.0;
  for (int i = 0; i < n; ++i)
    for (int k = i + 1; k >= 1; --k) coeff(k) -= poles(i) * coeff(k - 1);
  matrix<double> Am = matrix<double>::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) Am(i, i + 1) = 1.0;
  for (int j = 0; j < n; ++j) Am(n - 1, j) = -coeff(n - j);
  return Am;
}

matrix<double> output_with_dc_gain(const matrix<double>& Am, const matrix<double>& Bm,
                                   const matrix<double>& D, const matrix<double>& Y) {
  const auto n = Am.rows();
  const matrix<double> G =
      (matrix<double>::Identity(n, n) - Am).partialPivLu().solve(Bm); // DC map, n x p
  const matrix<double> Gp = G.completeOrthogonalDecomposition().pseudoInverse();
  return D * Gp + Y * (matrix<double>::Identity(n, n) - G * Gp);
}

/// A stable plant in companion form (always controllable from the first input) with distinct
/// poles in (-0.9, 0.9), and an output matrix chosen so that Cm (I - Am)^-1 Bm has full row
/// rank: no transmission zero at 1. Rate and input limits contain u(k-1) = 0.
mpc_problem random_problem(std::mt19937_64& rng, int n, int p, int q, int Np, int Nc) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  // companion matrix of prod (z - pole_i)
  vector<double> poles(n);
  for (int i = 0; i < n; ++i) poles(i) = -0.9 + 1.8 * (i + 0.5 + 0.4 * u(rng)) / n;
  const matrix<double> Am = companion_matrix(poles);
  matrix<double> Bm(n, p);
  for (auto& v : Bm.reshaped()) v = g(rng) * 0.3;
  Bm.col(0) = vector<double>::Unit(n, n - 1);
  matrix<double> D(q, p);
  for (auto& v : D.reshaped()) v = g(rng);
  D.leftCols(q) += 3.0 * matrix<double>::Identity(q, q); // full row rank
  matrix<double> Y(q, n);
  for (auto& v : Y.reshaped()) v = g(rng) * 0.2;
  const matrix<double> Cm = output_with_dc_gain(Am, Bm, D, Y);
  mpc_problem pb;
  pb.model = {Am, Bm, Cm};
  pb.prediction_horizon = Np;
  pb.control_horizon = Nc;
  pb.input_rate_weight = vector<double>::Constant(p, 0.1 + 0.5 * (u(rng) + 1.0));
  pb.limits.du_min = vector<double>::Constant(p, -0.3);
  pb.limits.du_max = vector<double>::Constant(p, 0.4);
  pb.limits.u_min = vector<double>::Constant(p, -1.0);
  pb.limits.u_max = vector<double>::Constant(p, 0.8);
  return pb;
}

/// min 1/2 x'Ex + x'F s.t. Mx <= gamma with a chosen optimum: the first `active` rows hold
/// with equality and multipliers in [0.5, 2]; the others have slack in [0.1, 1].
manufactured_qp manufacture_qp(std::mt19937_64& rng, int nv, int m, int active) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> lam(0.5, 2.0);
  std::uniform_real_distribution<double> slack(0.1, 1.0);
  matrix<double> L(nv, nv);
  for (auto& v : L.reshaped()) v = g(rng);
  manufactured_qp out;
  out.qp.E = L * L.transpose() + nv * matrix<double>::Identity(nv, nv);
  out.qp.M = matrix<double>(m, nv);
  for (auto& v : out.qp.M.reshaped()) v = g(rng);
  out.x = vector<double>(nv);
  for (auto& v : out.x) v = g(rng);
  out.lambda = vector<double>::Zero(m);
  out.qp.gamma = out.qp.M * out.x;
  for (int i = 0; i < m; ++i) {
    if (i < active) {
      out.lambda(i) = lam(rng);
    } else {
      out.qp.gamma(i) += slack(rng);
    }
  }
  out.qp.F = -out.qp.E * out.x - out.qp.M.transpose() * out.lambda;
  return out;
}

} // namespace qmpc::test

namespace qmpc {
template qp_structure<double> build_qp<double>(const mpc_problem&);
template qp_instance<double> instantiate<double>(const qp_structure<double>&, const vector<double>&,
                                                 const vector<double>&, const vector<double>&);
template hildreth_result<double> hildreth_literal<double>(const qp_instance<double>&,
                                                          const solver_settings&);
} // namespace qmpc
