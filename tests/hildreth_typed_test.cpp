// The online Hildreth step in every representation against the same procedure in reference
// precision (same budget, same sweeps), on Wang's constrained Example 1.2 and double
// integrator: the difference must stay within a bound stated per type from its resolution.

#include "support/problems.hpp"
#include "support/scalar_suite.hpp"
#include "support/seed.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/io.hpp>

#include <gtest/gtest.h>

namespace qmpc::test {
namespace {

template <class T>
class HildrethTyped : public ::testing::Test {};
using solver_scalars =
    ::testing::Types<double, float, Eigen::half, reference, fixed<15, 16>, fixed<7, 24>,
                     fixed<7, 24, round_floor>, fixed<31, 32>, fixed<15, 16, round_nearest, wrap>>;
TYPED_TEST_SUITE(HildrethTyped, solver_scalars, scalar_test_names);

mpc_problem constrained_example(bool double_integrator) {
  mpc_problem pb = wang_example_1_2(10.0);
  if (double_integrator) {
    pb.model = {(matrix<double>(2, 2) << 1, 1, 0, 1).finished(),
                (matrix<double>(2, 1) << 0.5, 1).finished(),
                (matrix<double>(1, 2) << 1, 0).finished()};
    pb.prediction_horizon = 20;
    pb.input_rate_weight = vector<double>::Constant(1, 0.1);
  }
  pb.limits.du_min = vector<double>::Constant(1, -0.1);
  pb.limits.du_max = vector<double>::Constant(1, 0.1);
  pb.limits.u_min = vector<double>::Constant(1, -0.3);
  pb.limits.u_max = vector<double>::Constant(1, 0.3);
  pb.solver.tolerance = 1e-7;
  return pb;
}

// Bound: the 40 sweeps multiply rounding errors of a few units of the type's resolution by
// the conditioning of these small problems (||E^-1 M'|| and ||T|| of order 1 to 10): 2000
// units absolute for fixed point, relative to max |dU| for floating types.
template <class T>
double bound_for(double scale) {
  const double res = scalar_traits<T>::resolution();
  if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) return 2000.0 * res;
  return 2000.0 * res * scale + 1e-40;
}

TYPED_TEST(HildrethTyped, AgreesWithReferenceWithinTypeBound) {
  using T = TypeParam;
  for (const bool di : {false, true}) {
    const mpc_problem pb = constrained_example(di);
    const auto s = build_qp<reference>(pb);
    const hildreth_matrices h = make_hildreth_matrices(s);
    // The largest offline entry decides whether T can hold the data at all (the double
    // integrator's 1 / T_ii reaches about 6129, beyond Q7.24): then setup must refuse it.
    double largest = 0;
    for (const matrix<reference>* m :
         {&h.Kx, &h.Kr, &h.M, &h.g0, &h.Gu, &h.Gx, &h.Tdual, &h.EinvMt, &h.neg_diag, &h.inv_diag})
      largest = std::max(largest, static_cast<double>(m->cwiseAbs().maxCoeff()));
    if (largest >= scalar_traits<T>::highest()) {
      EXPECT_THROW((void)make_hildreth_data<T>(h, pb.solver), format_range_error);
      continue;
    }
    const auto ref = make_hildreth_data<reference>(h, pb.solver);
    const auto data = make_hildreth_data<T>(h, pb.solver);
    hildreth_workspace<reference> wr(ref.dims);
    hildreth_workspace<T> wt(data.dims);
    const vector<double> x =
        di ? (vector<double>(3) << 0, 0, 0).finished() : (vector<double>(2) << 0.1, 0.2).finished();
    const vector<double> r = vector<double>::Ones(1);
    const vector<double> u = vector<double>::Zero(1);
    const auto ro = hildreth_online(ref, wr, matrix_cast<reference>(x), matrix_cast<reference>(r),
                                    matrix_cast<reference>(u), false);
    hildreth_online(data, wt, matrix_cast<T>(x), matrix_cast<T>(r), matrix_cast<T>(u), false);
    ASSERT_NE(ro.status, hildreth_status::unconstrained_optimal) << "the example must bind";
    const vector<double> dU_ref = matrix_cast<double>(wr.dU);
    const vector<double> dU = matrix_cast<double>(wt.dU);
    const double err = (dU - dU_ref).template lpNorm<Eigen::Infinity>();
    EXPECT_LE(err, bound_for<T>(dU_ref.template lpNorm<Eigen::Infinity>()))
        << (di ? "double integrator" : "example 1.2") << ": dU " << dU.transpose()
        << " vs reference " << dU_ref.transpose();
  }
}

} // namespace
} // namespace qmpc::test
