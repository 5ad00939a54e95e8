// The online step allocates nothing: Eigen's run-time malloc check is armed around it.
// eigen_assert is redefined to throw even in release builds (its own definition compiles away
// under NDEBUG), so this file is its own test program: no other translation unit may see a
// different eigen_assert.
#include <stdexcept>
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                                                                            \
  do {                                                                                             \
    if (!(x)) throw std::logic_error("Eigen assertion failed: " #x);                               \
  } while (false)
#include "support/problems.hpp"

#include <qmpc/core/controller.hpp>

#include <gtest/gtest.h>

namespace qmpc::test {
namespace {

template <class T>
class NoMalloc : public ::testing::Test {};
using types = ::testing::Types<double, float, fixed<15, 16>, fixed<31, 32>>;
TYPED_TEST_SUITE(NoMalloc, types);

TYPED_TEST(NoMalloc, ControllerStepDoesNotAllocate) {
  using T = TypeParam;
  mpc_problem pb = wang_example_1_2(10.0);
  pb.limits.du_min = vector<double>::Constant(1, -0.1);
  pb.limits.du_max = vector<double>::Constant(1, 0.1);
  pb.limits.u_min = vector<double>::Constant(1, -0.3);
  pb.limits.u_max = vector<double>::Constant(1, 0.3);
  pb.options.warm_start = true;
  pb.options.project_applied_move = true;
  mpc_controller<T> ctrl(make_controller_data<T>(pb), vector<T>::Zero(1), vector<T>::Zero(1));
  const vector<T> xm = vector<T>::Constant(1, scalar_traits<T>::from_double(0.0));
  const vector<T> r = vector<T>::Constant(1, scalar_traits<T>::from_double(2.0));
  controller_step<T> step{};
  controller_step<T> step2{};
  Eigen::internal::set_is_malloc_allowed(false);
  EXPECT_NO_THROW({
    step = ctrl.step(xm, r);
    step2 = ctrl.step(xm, r);
  });
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_NE(step.status, hildreth_status::unconstrained_optimal);
  EXPECT_GT(step2.sweeps, 0);
}

// The check itself works: an allocation inside the armed region is caught.
TEST(NoMallocCheck, CatchesAnAllocation) {
  Eigen::internal::set_is_malloc_allowed(false);
  EXPECT_THROW({ const vector<double> v(100); }, std::logic_error);
  Eigen::internal::set_is_malloc_allowed(true);
}

} // namespace
} // namespace qmpc::test
