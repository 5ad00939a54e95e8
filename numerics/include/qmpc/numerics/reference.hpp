#pragma once
// The reference scalar: 50 decimal digits (MPFR, 168-bit significand), expression templates off.
// MPFR with stack-allocated limbs was measured 1.7x faster than cpp_bin_float<50> on a 36x36
// matrix-vector product (bench/bench_scalars.cpp has the comparison).
//
// Never construct a reference value from a double literal meant to be exact beyond double
// precision: build it from integers, rationals or strings.

#include <boost/multiprecision/mpfr.hpp>

#include <Eigen/Core>

namespace qmpc {

inline constexpr unsigned reference_digits10 = 50;

using reference =
    boost::multiprecision::number<boost::multiprecision::mpfr_float_backend<
                                      reference_digits10, boost::multiprecision::allocate_stack>,
                                  boost::multiprecision::et_off>;

} // namespace qmpc

namespace Eigen {

// Written out rather than taken from <boost/multiprecision/eigen.hpp>, whose lowest() in Boost
// 1.74 returns the smallest positive value.
template <>
struct NumTraits<qmpc::reference> : GenericNumTraits<qmpc::reference> {
  using Real = qmpc::reference;
  using NonInteger = qmpc::reference;
  using Literal = qmpc::reference;
  using Nested = qmpc::reference;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 20,
    MulCost = 30
  };
  static Real epsilon() { return std::numeric_limits<Real>::epsilon(); }
  static Real dummy_precision() { return 1000 * epsilon(); }
  static Real highest() { return (std::numeric_limits<Real>::max)(); }
  static Real lowest() { return std::numeric_limits<Real>::lowest(); }
  static int digits10() { return static_cast<int>(qmpc::reference_digits10); }
  static int digits() { return std::numeric_limits<Real>::digits; }
  static Real infinity() { return std::numeric_limits<Real>::infinity(); }
  static Real quiet_NaN() { return std::numeric_limits<Real>::quiet_NaN(); }
};

} // namespace Eigen
