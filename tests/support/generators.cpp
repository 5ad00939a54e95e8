#include "support/generators.hpp"

#include <Eigen/Dense>

namespace qmpc::test {

std::ostream& operator<<(std::ostream& os, const problem_case& c) {
  const Eigen::IOFormat f(6, 0, ", ", "; ", "[", "]", "[", "]");
  os << "Am = " << c.pb.model.Am.format(f) << "\nBm = " << c.pb.model.Bm.format(f)
     << "\nCm = " << c.pb.model.Cm.format(f) << "\nN_p = " << c.pb.prediction_horizon
     << ", N_c = " << c.pb.control_horizon << ", rw = " << c.pb.input_rate_weight.transpose()
     << "\nx = " << c.x.transpose() << ", r = " << c.r.transpose()
     << ", u_prev = " << c.u_prev.transpose();
  const auto& l = c.pb.limits;
  if (l.du_min)
    os << "\ndu in [" << l.du_min->transpose() << "] .. [" << l.du_max->transpose() << "]";
  if (l.u_min) os << "\nu in [" << l.u_min->transpose() << "] .. [" << l.u_max->transpose() << "]";
  return os << "\nmax_sweeps = " << c.pb.solver.max_sweeps;
}

namespace gen_detail { // the grid of a shrinkable double
/// A double k / scale with k drawn from [lo, hi]: shrinks toward 0 (or lo).
inline double grid(int lo, int hi, double scale) { return *rc::gen::inRange(lo, hi + 1) / scale; }
} // namespace gen_detail

plant_model gen_plant(int n, int p, int q, bool integrators) {
  using gen_detail::grid;
  if (integrators) {
    matrix<double> Bm = matrix<double>::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      Bm(i, i) = grid(5, 200, 1000.0); // positive gains, like Ts / J
      for (int j = 0; j < n; ++j)
        if (j != i) Bm(i, j) = grid(-10, 10, 1000.0) / n; // diagonally dominant
    }
    return {matrix<double>::Identity(n, n), Bm, matrix<double>::Identity(n, n)};
  }
  vector<double> poles(n);
  for (int i = 0; i < n; ++i) poles(i) = -0.9 + 1.8 * (i + 0.5 + 0.4 * grid(-10, 10, 10.0)) / n;
  const matrix<double> Am = companion_matrix(poles);
  // Bm: column j has a 1 in row n-1-j (full column rank) and free entries above it;
  // column 0 is e_n, from which the companion form is controllable.
  matrix<double> Bm = matrix<double>::Zero(n, p);
  for (int j = 0; j < p; ++j) {
    Bm(n - 1 - j, j) = 1.0;
    if (j > 0)
      for (int i = 0; i < n - 1 - j; ++i) Bm(i, j) = grid(-10, 10, 20.0);
  }
  matrix<double> D(q, p); // full row rank: 3 I plus entries in [-1, 1] on the left block
  for (int i = 0; i < q; ++i)
    for (int j = 0; j < p; ++j) D(i, j) = grid(-10, 10, 10.0) + (i == j ? 3.0 : 0.0);
  matrix<double> Y(q, n);
  for (int i = 0; i < q; ++i)
    for (int j = 0; j < n; ++j) Y(i, j) = grid(-10, 10, 50.0);
  return {Am, Bm, output_with_dc_gain(Am, Bm, D, Y)};
}

rc::Gen<problem_case> gen_problem_case() {
  return rc::gen::exec([] {
    using gen_detail::grid;
    const bool integrators = *rc::gen::inRange(0, 4) == 0;
    const int n = *rc::gen::inRange(1, 7);
    const int p = integrators ? n : *rc::gen::inRange(1, std::min(3, n) + 1);
    const int q = integrators ? n : *rc::gen::inRange(1, p + 1);
    problem_case c;
    c.pb.model = gen_plant(integrators ? std::min(n, 3) : n, integrators ? std::min(n, 3) : p,
                           integrators ? std::min(n, 3) : q, integrators);
    const auto pp = c.pb.model.inputs();
    const auto qq = c.pb.model.outputs();
    const auto nn = c.pb.model.states();
    c.pb.control_horizon = *rc::gen::inRange(1, 6);
    c.pb.prediction_horizon = c.pb.control_horizon + *rc::gen::inRange(0, 16);
    c.pb.input_rate_weight = vector<double>(pp);
    for (Eigen::Index j = 0; j < pp; ++j) c.pb.input_rate_weight(j) = grid(1, 40, 20.0);
    vector<double> du_lo(pp), du_hi(pp), u_lo(pp), u_hi(pp);
    c.u_prev = vector<double>(pp);
    for (Eigen::Index j = 0; j < pp; ++j) {
      du_lo(j) = -grid(1, 100, 100.0);
      du_hi(j) = grid(1, 100, 100.0);
      u_lo(j) = -grid(1, 100, 50.0);
      u_hi(j) = grid(1, 100, 50.0);
      c.u_prev(j) = u_lo(j) + (u_hi(j) - u_lo(j)) * grid(0, 10, 10.0);
    }
    c.pb.limits.du_min = du_lo;
    c.pb.limits.du_max = du_hi;
    c.pb.limits.u_min = u_lo;
    c.pb.limits.u_max = u_hi;
    c.x = vector<double>(nn + qq);
    for (Eigen::Index i = 0; i < c.x.size(); ++i) c.x(i) = grid(-20, 20, 10.0);
    c.r = vector<double>(qq);
    for (Eigen::Index i = 0; i < qq; ++i) c.r(i) = grid(-20, 20, 10.0);
    return c;
  });
}

} // namespace qmpc::test
