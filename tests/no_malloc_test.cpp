// The online step allocates nothing. This program replaces the global operator new and delete
// with versions that count the allocations made while a thread has armed the count, so that an
// allocation anywhere inside the step (a std::vector, a std::string, an Eigen temporary through
// new) fails the test. It is its own test program: no other test sees the replaced operators.

#include "support/problems.hpp"

#include <qmpc/core/controller.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

namespace {
thread_local bool armed = false;
thread_local int allocations = 0;

void* allocate(std::size_t n) {
  if (armed) ++allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
} // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (armed) ++allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  if (armed) ++allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace qmpc::test {
namespace {

/// Counts the allocations while it lives.
class allocation_count {
public:
  allocation_count() {
    allocations = 0;
    armed = true;
  }
  ~allocation_count() { armed = false; }
  allocation_count(const allocation_count&) = delete;
  allocation_count& operator=(const allocation_count&) = delete;
  [[nodiscard]] int value() const { return allocations; }
};

template <class T>
class NoMalloc : public ::testing::Test {};
using types = ::testing::Types<double, float, fixed<15, 16>, fixed<7, 8>, fixed<31, 32>>;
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
  mpc_controller<T> ctrl(make_controller_data<T>(pb), vector<T>::Constant(1, T(0)),
                         vector<T>::Constant(1, T(0)));
  const vector<T> xm = vector<T>::Constant(1, scalar_traits<T>::from_double(0.0));
  const vector<T> r = vector<T>::Constant(1, scalar_traits<T>::from_double(2.0));
  controller_outcome<T> step{};
  controller_outcome<T> step2{};
  int count = -1;
  {
    const allocation_count allocs;
    step = ctrl.step(xm, r);
    step2 = ctrl.step(xm, r);
    count = allocs.value();
  }
  EXPECT_EQ(count, 0);
  EXPECT_NE(step.status, hildreth_status::unconstrained_optimal);
  EXPECT_GT(step2.sweeps, 0);
}

// The count itself works: an allocation inside the armed region is seen.
TEST(NoMallocCheck, CatchesAnAllocation) {
  int count = 0;
  {
    const allocation_count allocs;
    const std::vector<double> v(100);
    count = allocs.value();
    EXPECT_EQ(v.size(), 100U);
  }
  EXPECT_EQ(count, 1);
}

} // namespace
} // namespace qmpc::test
