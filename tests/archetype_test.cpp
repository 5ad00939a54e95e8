// Genericity is tested, not assumed: the controller compiles and runs on the archetype scalar
// (the smallest type the `scalar` concept admits), and computes bit for bit what it computes in
// double, over a closed loop that binds its limits.

#include "support/archetype.hpp"
#include "support/problems.hpp"

#include <qmpc/core/controller.hpp>

#include <gtest/gtest.h>

#include <vector>

namespace qmpc::test {
namespace {

static_assert(scalar<archetype>);
static_assert(!scalar<int>, "int has no scalar_traits");
static_assert(!scalar<long double>, "long double has no scalar_traits");

template <class T>
struct loop_run {
  std::vector<double> u;
  std::vector<int> sweeps;
};

/// The controller in T on a plant in double, through the portable step itself.
template <class T>
loop_run<T> run(const mpc_problem& pb, int steps) {
  const controller_data<T> data = make_controller_data<T>(pb);
  const step_dims& d = data.solver.dims;
  const auto n = static_cast<std::size_t>(d.n);
  const auto p = static_cast<std::size_t>(d.p);
  std::vector<T> x_unc(static_cast<std::size_t>(d.nu)), K(static_cast<std::size_t>(d.m)),
      lambda(K.size()), dU(x_unc.size()), x(static_cast<std::size_t>(d.nx())), xm_prev(n, T(0)),
      u_prev(p, T(0)), u(p), du(p), xm(n), r(static_cast<std::size_t>(d.q));
  std::vector<typename scalar_traits<T>::accumulator> g(K.size());
  for (auto& v : lambda) v = T(0);
  for (auto& v : r) v = scalar_traits<T>::from_double(1.0);
  const controller_buffers<T> b{
      {x_unc.data(), K.data(), lambda.data(), g.data(), dU.data(), nullptr, nullptr, nullptr},
      x.data(),
      xm_prev.data(),
      u_prev.data(),
      u.data(),
      du.data()};
  vector<double> plant = vector<double>::Zero(d.n);
  loop_run<T> out;
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < n; ++i)
      xm[i] = scalar_traits<T>::from_double(plant(static_cast<Eigen::Index>(i)));
    const controller_outcome<T> o = controller_step(data.view(), b, xm.data(), r.data());
    out.sweeps.push_back(o.sweeps);
    vector<double> u_d(d.p);
    for (std::size_t j = 0; j < p; ++j) {
      u_d(static_cast<Eigen::Index>(j)) = scalar_traits<T>::to_double(u[j]);
      out.u.push_back(u_d(static_cast<Eigen::Index>(j)));
    }
    plant = pb.model.Am * plant + pb.model.Bm * u_d;
  }
  return out;
}

TEST(Archetype, RunsTheControllerBitForBitAsDouble) {
  mpc_problem pb = wang_example_1_2(1.0);
  pb.limits.du_min = vector<double>::Constant(1, -0.05);
  pb.limits.du_max = vector<double>::Constant(1, 0.05);
  pb.limits.u_min = vector<double>::Constant(1, -0.4);
  pb.limits.u_max = vector<double>::Constant(1, 0.4);
  const loop_run<archetype> a = run<archetype>(pb, 40);
  const loop_run<double> d = run<double>(pb, 40);
  EXPECT_EQ(a.u, d.u);
  EXPECT_EQ(a.sweeps, d.sweeps);
  int constrained = 0;
  for (const int s : d.sweeps) constrained += s > 0 ? 1 : 0;
  EXPECT_GT(constrained, 5) << "the loop must bind its limits to exercise the sweeps";
}

} // namespace
} // namespace qmpc::test
