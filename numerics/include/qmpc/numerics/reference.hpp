#pragma once
// Host side. The reference scalar: 50 decimal digits (MPFR, 168-bit significand), expression
// templates off, with its traits, and the exact conversions between it and every scalar
// (to_reference, from_reference, scalar_cast, matrix_cast).
//
// MPFR with stack-allocated limbs was measured 1.7x faster than cpp_bin_float<50> on a 36x36
// matrix-vector product (bench/bench_scalars.cpp has the comparison).
//
// Never construct a reference value from a double literal meant to be exact beyond double
// precision: build it from integers, rationals or strings.

#include <qmpc/numerics/scalar_traits.hpp>

#include <boost/multiprecision/mpfr.hpp>

#include <Eigen/Core>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace qmpc {

inline constexpr unsigned reference_digits10 = 50;

using reference =
    boost::multiprecision::number<boost::multiprecision::mpfr_float_backend<
                                      reference_digits10, boost::multiprecision::allocate_stack>,
                                  boost::multiprecision::et_off>;

template <>
struct scalar_traits<reference> {
  using accumulator = reference;
  static constexpr scalar_kind kind = scalar_kind::multiprecision;
  static constexpr int precision_bits = std::numeric_limits<reference>::digits;

  static const char* name() { return "mp50"; }
  static reference from_double(double x) { return reference(x); }
  static double to_double(const reference& x) { return mpfr_get_d(x.backend().data(), MPFR_RNDN); }
  static double resolution() {
    return static_cast<double>(std::numeric_limits<reference>::epsilon());
  }
  static double lowest() { return -std::numeric_limits<double>::infinity(); }
  static double highest() { return std::numeric_limits<double>::infinity(); }
  static double default_tolerance() { return 1e-7; }
  static accumulator zero_accumulator() { return reference(0); }
  /// acc += a * b with the same two roundings as that expression, without constructing (and
  /// zeroing) a temporary for the product: most of the reference's time is in these.
  static void mac(accumulator& acc, const reference& a, const reference& b) {
    thread_local reference product;
    mpfr_mul(product.backend().data(), a.backend().data(), b.backend().data(), MPFR_RNDN);
    mpfr_add(acc.backend().data(), acc.backend().data(), product.backend().data(), MPFR_RNDN);
  }
  static reference round(const accumulator& acc) { return acc; }
  static bool is_finite(const reference& x) { return boost::multiprecision::isfinite(x); }
};

namespace detail {

/// Rounds x to double with round-to-odd, so that a second rounding to fewer than 52 bits
/// (float, half, bfloat16) gives the correctly rounded result (no double-rounding error).
inline double reference_to_double_odd(const reference& x) {
  double d = mpfr_get_d(x.backend().data(), MPFR_RNDZ);
  if (std::isfinite(d) && mpfr_cmp_d(x.backend().data(), d) != 0) {
    d = std::bit_cast<double>(std::bit_cast<std::uint64_t>(d) | 1U);
  }
  return d;
}

/// from_reference rounds into a Q format through the value rounded to odd in double where
/// |x| 2^F < 2^exact_double_rounding_bits: a double's 53 bits are then at least two more than the
/// integer |x| 2^F and its midpoint need.
inline constexpr int exact_double_rounding_bits = 50;

} // namespace detail

/// x in reference precision, exactly (every scalar's values are exact in 50 digits).
template <scalar T>
reference to_reference(const T& x) {
  using tr = scalar_traits<T>;
  if constexpr (tr::kind == scalar_kind::multiprecision) {
    return x;
  } else if constexpr (tr::kind == scalar_kind::fixed_point) {
    return ldexp(reference(static_cast<long long>(tr::to_raw(x))), -tr::fraction_bits());
  } else {
    return reference(tr::to_double(x)); // a binary float's double is exact
  }
}

/// x rounded once, correctly, into T.
template <scalar T>
T from_reference(const reference& x) {
  using tr = scalar_traits<T>;
  if constexpr (tr::kind == scalar_kind::multiprecision) {
    return x;
  } else if constexpr (tr::kind == scalar_kind::fixed_point) {
    // Where |x| 2^F < 2^detail::exact_double_rounding_bits, x rounded to odd in double lies in
    // the same cell of the format's grid as x, on the same side of its midpoint, and on a grid
    // point or a midpoint only where x is: rounding that double per the format's rule is rounding
    // x, without a 50-digit operation. Within half the format's range the result cannot overflow,
    // so no event is lost; elsewhere the exact path.
    const double odd = detail::reference_to_double_odd(x);
    if (std::fabs(odd) <= tr::highest() / 2 &&
        std::fabs(odd) < std::ldexp(1.0, detail::exact_double_rounding_bits - tr::fraction_bits()))
      return tr::from_floating(odd);
    return tr::template from_floating<reference>(x);
  } else if constexpr (tr::precision_bits >= 53) {
    return tr::from_double(mpfr_get_d(x.backend().data(), MPFR_RNDN));
  } else {
    return tr::from_double(detail::reference_to_double_odd(x));
  }
}

/// Converts between scalar types with one correct rounding (through the reference when neither
/// side is double).
template <scalar To, scalar From>
To scalar_cast(const From& x) {
  if constexpr (std::same_as<To, From>) {
    return x;
  } else if constexpr (std::same_as<From, double>) {
    return scalar_traits<To>::from_double(x);
  } else if constexpr (std::same_as<To, double>) {
    return scalar_traits<From>::to_double(x);
  } else if constexpr (std::same_as<From, reference>) {
    return from_reference<To>(x);
  } else {
    return from_reference<To>(to_reference(x));
  }
}

/// Element-wise scalar_cast of a matrix or vector.
template <scalar To, class Derived>
Eigen::Matrix<To, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime>
matrix_cast(const Eigen::MatrixBase<Derived>& m) {
  using From = typename Derived::Scalar;
  Eigen::Matrix<To, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime> out(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = scalar_cast<To, From>(m(i, j));
  return out;
}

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
