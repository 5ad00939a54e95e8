#pragma once
// The scalar types of the traits' typed suites (scalar_traits_test.cpp, products_sign_test.cpp)
// and the names googletest gives a typed suite's tests from a scalar's name.

#include "support/seed.hpp"

#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/reference.hpp>

#include <gtest/gtest.h>

#include <string>

namespace qmpc::test {

/// Every family of scalar: the floating-point types, the reference and Q formats of 16-, 32- and
/// 64-bit storage under several policies, one with its events counted.
using traits_suite_scalars =
    ::testing::Types<double, float, Eigen::half, Eigen::bfloat16, reference, fixed<15, 16>,
                     fixed<7, 24, round_floor>, fixed<3, 12, round_nearest_even, wrap>,
                     fixed<31, 32>, counted_fixed<7, 8, round_nearest, checked>>;

/// A typed suite's test names from the scalar's name (q7.24:floor -> q7_24_floor).
class scalar_test_names {
public:
  template <class T>
  static std::string GetName(int) {
    return test_name(std::string(scalar_traits<T>::name()));
  }
};

} // namespace qmpc::test
