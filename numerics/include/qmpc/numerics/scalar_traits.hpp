#pragma once
// scalar_traits<T>: everything the rest of qmpc may ask of a scalar type. No code outside
// numerics/ branches on the scalar type; it asks these traits instead.
//
// Covered: double (f64), float (f32), Eigen::half (f16), Eigen::bfloat16 (bf16), the reference
// type (mp50) and every qmpc::fixed<I, F, R, O> ("q15.16", "q15.16:floor:wrap", ...).

#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/fixed.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <string>

namespace qmpc {

enum class scalar_kind {
  binary_float,  ///< IEEE-style binary floating point: resolution is relative
  fixed_point,   ///< Q format: resolution is absolute (one LSB)
  multiprecision ///< the reference
};

template <class T>
struct scalar_traits; // specialised below for every supported type

namespace detail {

/// Rounds x to double with round-to-odd, so that a second rounding to fewer than 52 bits
/// (float, half, bfloat16) gives the correctly rounded result (no double-rounding error).
inline double reference_to_double_odd(const reference& x) {
  double d = mpfr_get_d(x.backend().data(), MPFR_RNDZ);
  if (std::isfinite(d) && reference(d) != x) {
    d = std::bit_cast<double>(std::bit_cast<std::uint64_t>(d) | 1U);
  }
  return d;
}

/// Rounds a double to float with round-to-odd (see above).
inline float double_to_float_odd(double x) {
  if (!std::isfinite(x)) return static_cast<float>(x);
  float f = static_cast<float>(x);
  if (std::isinf(f) || static_cast<double>(f) == x) return f;
  if (std::fabs(static_cast<double>(f)) > std::fabs(x)) f = std::nextafter(f, 0.0F);
  return std::bit_cast<float>(std::bit_cast<std::uint32_t>(f) | 1U);
}

/// Traits shared by the binary floating-point types. Arithmetic is the type's own: every
/// operation rounds once to T (Eigen::half and bfloat16 compute in float and round back, which
/// is correctly rounded because float has more than 2p + 2 bits).
template <class T, int Bits>
struct float_traits_base {
  using accumulator = T;
  static constexpr scalar_kind kind = scalar_kind::binary_float;
  static constexpr int precision_bits = Bits; ///< significand bits, implicit bit included

  static T from_double(double x) {
    if constexpr (Bits >= 53) {
      return static_cast<T>(x);
    } else if constexpr (Bits == 24) {
      return static_cast<float>(x);
    } else {
      return T(double_to_float_odd(x)); // float -> T rounds to nearest even
    }
  }
  static double to_double(T x) {
    if constexpr (Bits >= 53) {
      return x;
    } else {
      return static_cast<double>(static_cast<float>(x)); // exact
    }
  }
  static T from_reference(const reference& x) {
    if constexpr (Bits >= 53) {
      return static_cast<T>(mpfr_get_d(x.backend().data(), MPFR_RNDN));
    } else {
      return from_double(reference_to_double_odd(x));
    }
  }
  static reference to_reference(T x) { return reference(to_double(x)); } // exact

  /// Spacing of the type at 1 (relative resolution), 2^(1-p). Not NumTraits<T>::epsilon():
  /// Eigen 3.4.0 gives 2^-13 for half, whose spacing at 1 is 2^-10.
  static double resolution() { return std::ldexp(1.0, 1 - Bits); }
  static double lowest() { return to_double(Eigen::NumTraits<T>::lowest()); }
  static double highest() { return to_double(Eigen::NumTraits<T>::highest()); }
  static double smallest_positive() { return to_double(std::numeric_limits<T>::denorm_min()); }

  /// The seed's 1e-7, raised for the narrow types to (16 eps)^2: the squared change that
  /// rounding alone leaves in multipliers of order one, so the stop test can pass.
  static double default_tolerance() {
    const double e = 16.0 * resolution();
    return std::max(1e-7, e * e);
  }

  static accumulator zero_accumulator() { return T(0); }
  /// acc + a b with two roundings (contraction is disabled in qmpc builds).
  static void mac(accumulator& acc, T a, T b) { acc = acc + a * b; }
  static T round(const accumulator& acc) { return acc; }
  static bool is_finite(T x) { return std::isfinite(to_double(x)); }
  /// The core announces each named quantity it computes (see instrumented.hpp): a no-op here.
  static void observe(const char*, const T&) {}
};

} // namespace detail

template <>
struct scalar_traits<double> : detail::float_traits_base<double, 53> {
  static std::string name() { return "f64"; }
};

template <>
struct scalar_traits<float> : detail::float_traits_base<float, 24> {
  static std::string name() { return "f32"; }
};

template <>
struct scalar_traits<Eigen::half> : detail::float_traits_base<Eigen::half, 11> {
  static std::string name() { return "f16"; }
};

template <>
struct scalar_traits<Eigen::bfloat16> : detail::float_traits_base<Eigen::bfloat16, 8> {
  static std::string name() { return "bf16"; }
};

template <>
struct scalar_traits<reference> {
  using accumulator = reference;
  static constexpr scalar_kind kind = scalar_kind::multiprecision;
  static constexpr int precision_bits = std::numeric_limits<reference>::digits;

  static std::string name() { return "mp" + std::to_string(reference_digits10); }
  static reference from_double(double x) { return reference(x); }
  static double to_double(const reference& x) { return mpfr_get_d(x.backend().data(), MPFR_RNDN); }
  static reference from_reference(const reference& x) { return x; }
  static reference to_reference(const reference& x) { return x; }
  static double resolution() {
    return static_cast<double>(std::numeric_limits<reference>::epsilon());
  }
  static double lowest() { return -std::numeric_limits<double>::infinity(); }
  static double highest() { return std::numeric_limits<double>::infinity(); }
  static double smallest_positive() { return 0.0; }
  static double default_tolerance() { return 1e-7; }
  static accumulator zero_accumulator() { return reference(0); }
  static void mac(accumulator& acc, const reference& a, const reference& b) { acc += a * b; }
  static reference round(const accumulator& acc) { return acc; }
  static bool is_finite(const reference& x) { return boost::multiprecision::isfinite(x); }
  static void observe(const char*, const reference&) {}
};

namespace detail {
template <class Rep>
struct fixed_accumulator_rep {
  using type = std::int64_t; // int16 and int32 storage: products fit in int64
};
template <>
struct fixed_accumulator_rep<std::int64_t> {
  using type = int128;
};
} // namespace detail

template <int I, int F, class R, class O>
struct scalar_traits<fixed<I, F, R, O>> {
  using T = fixed<I, F, R, O>;
  using acc_rep = typename detail::fixed_accumulator_rep<typename T::rep>::type;

  /// A wide accumulator of exact products (scale 2^-2F): the target's 64-bit (or 128-bit)
  /// multiply-accumulate. Overflow of the accumulator itself follows the format's policy and is
  /// counted.
  struct accumulator {
    acc_rep value = 0;
  };

  static constexpr scalar_kind kind = scalar_kind::fixed_point;
  static constexpr int precision_bits = F;

  static std::string name() { return T::format_name(); }
  static T from_double(double x) { return T(x); }
  static double to_double(T x) { return static_cast<double>(x); }
  static T from_reference(const reference& x) { return T::from_floating(x); }
  static reference to_reference(T x) {
    return ldexp(reference(static_cast<long long>(x.raw())), -F); // exact
  }
  /// One LSB, 2^-F (absolute resolution).
  static double resolution() { return T::resolution(); }
  static double lowest() { return static_cast<double>(T::lowest()); }
  static double highest() { return static_cast<double>(T::highest()); }
  static double smallest_positive() { return T::resolution(); }

  /// The seed's 1e-7, raised to one LSB where 1e-7 is finer than the format: the squared norm
  /// is rounded once into the format, so below one LSB the test `d2 < tol` could never pass.
  static double default_tolerance() { return std::max(1e-7, T::resolution()); }

  static accumulator zero_accumulator() { return {}; }
  static void mac(accumulator& acc, T a, T b) {
    const auto p = static_cast<acc_rep>(static_cast<acc_rep>(a.raw()) * b.raw());
    acc_rep sum{};
    if (__builtin_add_overflow(acc.value, p, &sum)) {
      if constexpr (std::same_as<O, wrap>) {
        ++detail::tls_fixed_events.counts.wraps; // sum holds the two's-complement result
      } else {
        ++detail::tls_fixed_events.counts.saturations;
        sum = p > 0 ? max_acc() : min_acc();
      }
    }
    acc.value = sum;
  }
  /// The accumulated sum rounded once (per R) into the format (range per O).
  static T round(const accumulator& acc) {
    return T::from_raw(T::finish(static_cast<int128>(detail::round_shift<R>(acc.value, F)), "mac",
                                 0.0, 0.0, 0, 0));
  }
  static bool is_finite(T) { return true; }
  static void observe(const char*, const T&) {}

private:
  static constexpr acc_rep max_acc() {
    return static_cast<acc_rep>(~static_cast<acc_rep>(0) &
                                ~(static_cast<acc_rep>(1) << (8 * sizeof(acc_rep) - 1)));
  }
  static constexpr acc_rep min_acc() { return static_cast<acc_rep>(-max_acc() - 1); }
};

/// A type qmpc can run on.
template <class T>
concept scalar = requires(T a, T b, typename scalar_traits<T>::accumulator acc, double d,
                          const reference& ref) {
  { scalar_traits<T>::name() } -> std::convertible_to<std::string>;
  { scalar_traits<T>::kind } -> std::convertible_to<scalar_kind>;
  { scalar_traits<T>::from_double(d) } -> std::same_as<T>;
  { scalar_traits<T>::to_double(a) } -> std::same_as<double>;
  { scalar_traits<T>::from_reference(ref) } -> std::same_as<T>;
  { scalar_traits<T>::to_reference(a) } -> std::same_as<reference>;
  { scalar_traits<T>::resolution() } -> std::same_as<double>;
  { scalar_traits<T>::lowest() } -> std::same_as<double>;
  { scalar_traits<T>::highest() } -> std::same_as<double>;
  { scalar_traits<T>::default_tolerance() } -> std::same_as<double>;
  { scalar_traits<T>::zero_accumulator() } -> std::same_as<typename scalar_traits<T>::accumulator>;
  scalar_traits<T>::mac(acc, a, b);
  { scalar_traits<T>::round(acc) } -> std::same_as<T>;
  { scalar_traits<T>::is_finite(a) } -> std::same_as<bool>;
  scalar_traits<T>::observe("name", a);
  { a + b } -> std::convertible_to<T>;
  { a - b } -> std::convertible_to<T>;
  { a* b } -> std::convertible_to<T>;
  { -a } -> std::convertible_to<T>;
  { a < b } -> std::convertible_to<bool>;
};

/// x rounded into T from a double.
template <scalar T>
T to_scalar(double x) {
  return scalar_traits<T>::from_double(x);
}

/// A sum of products through the type's multiply-accumulate: in fixed point every product is
/// exact in the wide accumulator and result() rounds once.
template <scalar T>
class dot_accumulator {
public:
  /// Adds sum_i a(i) b(i) for two equally long vector expressions.
  template <class A, class B>
  dot_accumulator& add(const A& a, const B& b) {
    for (Eigen::Index i = 0; i < a.size(); ++i) scalar_traits<T>::mac(acc_, a(i), b(i));
    return *this;
  }
  dot_accumulator& add_product(const T& a, const T& b) {
    scalar_traits<T>::mac(acc_, a, b);
    return *this;
  }
  [[nodiscard]] T result() const { return scalar_traits<T>::round(acc_); }

private:
  typename scalar_traits<T>::accumulator acc_ = scalar_traits<T>::zero_accumulator();
};

/// The dot product of two equally long vector expressions (single rounding in fixed point).
template <scalar T, class A, class B>
T dot(const A& a, const B& b) {
  return dot_accumulator<T>().add(a, b).result();
}

/// out(i) = A.row(i) v for every row, without allocating.
template <scalar T, class Mat, class Vec, class Out>
void mat_vec(const Mat& A, const Vec& v, Out& out) {
  for (Eigen::Index i = 0; i < A.rows(); ++i) out(i) = dot<T>(A.row(i), v);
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
    return scalar_traits<To>::from_reference(x);
  } else {
    return scalar_traits<To>::from_reference(scalar_traits<From>::to_reference(x));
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
