#pragma once
// scalar_traits<T>: everything the rest of qmpc may ask of a scalar type, and the `scalar`
// concept. No code outside numerics/ branches on the scalar type; it asks these traits instead.
//
// Portable (target code includes it): double (f64), float (f32) and every
// qmpc::fixed<I, F, R, O, E> ("q15.16", "q15.16:floor:wrap", ...). The host adds Eigen::half and
// Eigen::bfloat16 (eigen.hpp), the 50-digit reference (reference.hpp) and the run-time Q format
// (qvalue.hpp).

#include <qmpc/numerics/fixed.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <string_view>
#include <type_traits>

namespace qmpc {

enum class scalar_kind {
  binary_float,  ///< IEEE-style binary floating point: resolution is relative
  fixed_point,   ///< Q format: resolution is absolute (one LSB)
  multiprecision ///< the reference
};

/// Specialised for every supported type; a type without a specialisation is not a scalar.
template <class T>
struct scalar_traits;

template <class T>
concept has_scalar_traits = requires {
  sizeof(scalar_traits<T>);
};

namespace detail {

/// Rounds a double to float with round-to-odd, so that a second rounding to fewer than 23 bits
/// (half, bfloat16) gives the correctly rounded result (no double-rounding error).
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
      return static_cast<double>(x);
    } else {
      return static_cast<double>(static_cast<float>(x)); // exact
    }
  }

  /// Spacing of the type at 1 (relative resolution), 2^(1-p). Not NumTraits<T>::epsilon():
  /// Eigen 3.4.0 gives 2^-13 for half, whose spacing at 1 is 2^-10.
  static double resolution() { return std::ldexp(1.0, 1 - Bits); }
  static double lowest() { return to_double(std::numeric_limits<T>::lowest()); }
  static double highest() { return to_double(std::numeric_limits<T>::max()); }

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
};

template <class Rep>
struct fixed_accumulator_rep {
  using type = std::int64_t; // int16 and int32 storage: products fit in int64
};
#if defined(QMPC_HAS_INT128)
template <>
struct fixed_accumulator_rep<std::int64_t> {
  using type = int128;
};
#endif

} // namespace detail

template <>
struct scalar_traits<double> : detail::float_traits_base<double, 53> {
  static constexpr const char* name() { return "f64"; }
};

template <>
struct scalar_traits<float> : detail::float_traits_base<float, 24> {
  static constexpr const char* name() { return "f32"; }
};

template <int I, int F, class R, class O, class E>
struct scalar_traits<fixed<I, F, R, O, E>> {
  using T = fixed<I, F, R, O, E>;
  using acc_rep = typename detail::fixed_accumulator_rep<typename T::rep>::type;

  /// A wide accumulator of exact products (scale 2^-2F): the target's 64-bit (or 128-bit)
  /// multiply-accumulate. Overflow of the accumulator itself follows the format's policy and is
  /// reported to its event policy.
  struct accumulator {
    acc_rep value = 0;
  };

  static constexpr scalar_kind kind = scalar_kind::fixed_point;
  /// Whether its operations count their events (saturations, wraps) as they happen.
  static constexpr bool counts_events = E::records;
  /// Whether a sum that leaves the accumulator wraps (else it saturates: a sum of terms >= 0 with
  /// one above 0 stays above 0).
  static constexpr bool accumulator_wraps() { return std::same_as<O, wrap>; }
  static constexpr int precision_bits = F;
  /// The accumulator's width in bits (a sum of products leaves it beyond 2^(bits-1) - 1).
  static constexpr int accumulator_bits() { return 8 * static_cast<int>(sizeof(acc_rep)); }
  /// The value with raw integer r, or the highest value where r is beyond it (r >= 0).
  static constexpr T from_raw_clamped(std::int64_t r) {
    const std::int64_t top = T::highest().raw();
    return T::from_raw(static_cast<typename T::rep>(r < top ? r : top));
  }

  static constexpr const char* name() { return T::format_name(); }
  static T from_double(double x) { return T(x); }
  static double to_double(T x) { return static_cast<double>(x); }
  /// Rounds a double or a multiprecision value into the format (reference.hpp uses it).
  template <class Fl>
  static T from_floating(const Fl& x) {
    return T::from_floating(x);
  }
  static constexpr std::int64_t to_raw(T x) { return x.raw(); }
  static constexpr int fraction_bits() { return F; }
  /// One LSB, 2^-F (absolute resolution).
  static double resolution() { return T::resolution(); }
  static double lowest() { return static_cast<double>(T::lowest()); }
  static double highest() { return static_cast<double>(T::highest()); }

  /// The seed's 1e-7, raised to one LSB where 1e-7 is finer than the format: the squared norm
  /// is rounded once into the format, so below one LSB the test `d2 < tol` could never pass.
  static double default_tolerance() { return std::max(1e-7, T::resolution()); }

  static constexpr accumulator zero_accumulator() { return {}; }
  static constexpr void mac(accumulator& acc, T a, T b) {
    // the exact product in twice the storage (one 32-bit multiply for 16-bit storage, one
    // 32 x 32 -> 64 for 32-bit), then widened into the accumulator
    const auto p = static_cast<acc_rep>(detail::mul_wide(a.raw(), b.raw()));
    acc_rep sum{};
    if (__builtin_add_overflow(acc.value, p, &sum)) {
      if constexpr (std::same_as<O, wrap>) {
        E::wrap(); // sum holds the two's-complement result
      } else {
        E::saturation();
        sum = p > 0 ? max_acc() : min_acc();
      }
    }
    acc.value = sum;
  }
  /// mac where the caller has proven that the sum stays within the accumulator (the step's
  /// incremental dual update, under its guard): the same result without the overflow test.
  static constexpr void mac_in_range(accumulator& acc, T a, T b) {
#if defined(__GNUC__) && defined(__arm__)
    // The dual update's b is a multiplier's change, which GCC knows as the result of a clamp in
    // the wide type; on 32-bit ARM it then multiplied by that whole wide value (a Cortex-M4 in
    // q15.16: umull, mul and mla a term, where one smlal does). An empty asm statement, which
    // changes nothing, hides where the raw integer came from: the product is one widening
    // multiply-accumulate. (A 64-bit host multiplies in one instruction either way.)
    typename T::rep b_raw = b.raw();
    if (!std::is_constant_evaluated()) asm("" : "+r"(b_raw));
    acc.value += static_cast<acc_rep>(detail::mul_wide(a.raw(), b_raw));
#else
    acc.value += static_cast<acc_rep>(detail::mul_wide(a.raw(), b.raw()));
#endif
  }
  /// -acc, exact; the lowest sum, which has no opposite, saturates or wraps (per O) as a sum
  /// leaving the accumulator does (the two-sided rows' opposite row, core/hildreth_step.hpp).
  static constexpr accumulator negate(const accumulator& acc) {
    acc_rep v{};
    if (__builtin_sub_overflow(acc_rep{0}, acc.value, &v)) {
      if constexpr (std::same_as<O, wrap>) {
        E::wrap(); // v holds the two's-complement result
      } else {
        E::saturation();
        v = max_acc();
      }
    }
    return {v};
  }
  /// The accumulated sum rounded once (per R) into the format (range per O).
  static constexpr T round(const accumulator& acc) {
    return T::from_raw(T::finish(detail::round_shift<R>(acc.value, F), "mac", 0.0, 0.0, 0, 0));
  }
  static constexpr bool is_finite(T) { return true; }
  /// Saturation keeps a product's sign; wrapping can turn it (products_keep_sign below).
  static constexpr bool products_keep_sign() { return !std::same_as<O, wrap>; }

private:
  static constexpr acc_rep max_acc() {
    return static_cast<acc_rep>(~static_cast<acc_rep>(0) &
                                ~(static_cast<acc_rep>(1) << (8 * sizeof(acc_rep) - 1)));
  }
  static constexpr acc_rep min_acc() { return static_cast<acc_rep>(-max_acc() - 1); }
};

/// Whether a sum of products can leave T's accumulator (fixed point: the accumulator has a
/// width, and leaving it follows the format's overflow policy). The step's incremental dual
/// update then runs under a guard (core/hildreth.hpp, dual_lambda_guard); floating point never
/// needs one.
template <class T>
inline constexpr bool accumulator_can_overflow = scalar_traits<T>::kind == scalar_kind::fixed_point;

/// Whether T states its accumulator's width (accumulator_bits, from_raw_clamped), so that the
/// guard can be computed; a type that can overflow without saying so gets the guard 0 (the step
/// then never updates incrementally once a multiplier is positive).
template <class T>
inline constexpr bool accumulator_width_known = requires {
  scalar_traits<T>::accumulator_bits();
  scalar_traits<T>::from_raw_clamped(std::int64_t{});
};

/// Whether T states that the rounded product of two values >= 0 is never negative (a Q format
/// unless it wraps on overflow). The step then sets lambda_i = 0 where w_i >= 0 without forming
/// -(w_i / T_ii), which cannot be positive there: in a Q format that skips a wide multiply, a
/// rounding shift and a range check (Cortex-M4F, the built-in scenario's constrained step:
/// q15.16 3.9% fewer instructions). Floating point keeps the seed's expression: f32 on the
/// Cortex-M4F, whose FPU multiplies in one instruction, ran 1.9% more instructions with it. A
/// type that does not say gets the multiply every time. The product left out is one whose result
/// the step discards: where it would have saturated, no saturation is counted any more, as the
/// target's step does not form it either.
template <class T>
bool products_keep_sign() {
  if constexpr (requires { scalar_traits<T>::products_keep_sign(); }) {
    return scalar_traits<T>::products_keep_sign();
  } else {
    return false;
  }
}

/// Whether T's operations count events as they happen (a Q format with counted_events, the
/// run-time format): work that a step leaves out because its result is known would then be
/// missing from the counts.
template <class T>
constexpr bool counts_events_of() {
  if constexpr (requires { typename std::bool_constant<scalar_traits<T>::counts_events>; }) {
    return scalar_traits<T>::counts_events;
  } else {
    return false;
  }
}
template <class T>
inline constexpr bool counts_events = counts_events_of<T>();

/// Whether a sum that leaves T's accumulator wraps (a Q format that wraps; floating point and a
/// type that does not say: no).
template <class T>
bool accumulator_wraps() {
  if constexpr (requires { scalar_traits<T>::accumulator_wraps(); }) {
    return scalar_traits<T>::accumulator_wraps();
  } else {
    return false;
  }
}

/// Whether T rounds relative to a value's size (floating point, the reference), so that a
/// computed sum's error grows with its terms: the polish then checks that its KKT point is clear
/// of that error (core/hildreth_step.hpp). A Q format's sums are exact in the accumulator and
/// rounded once: their error is an LSB whatever the terms.
template <class T>
inline constexpr bool rounds_relative = scalar_traits<T>::kind != scalar_kind::fixed_point;

/// Where rounds_relative<T>: epsilon, the spacing of T's values at 1 (twice the unit roundoff u),
/// in T.
template <class T>
T relative_epsilon() {
  static_assert(rounds_relative<T>);
  static_assert(std::numeric_limits<T>::is_specialized,
                "qmpc: a floating-point scalar needs std::numeric_limits<T> (its epsilon bounds "
                "the polish's roundings); without it epsilon() would be T(), zero");
  return std::numeric_limits<T>::epsilon();
}

/// A type qmpc can run on: what the online step computes with, what the host needs to round
/// data into it and judge it.
template <class T>
concept scalar = has_scalar_traits<T> && std::copyable<T> &&
    requires(T a, T b, typename scalar_traits<T>::accumulator acc, double d) {
  { scalar_traits<T>::kind } -> std::convertible_to<scalar_kind>;
  { scalar_traits<T>::name() } -> std::convertible_to<std::string_view>;
  { scalar_traits<T>::from_double(d) } -> std::same_as<T>;
  { scalar_traits<T>::to_double(a) } -> std::same_as<double>;
  { scalar_traits<T>::resolution() } -> std::same_as<double>;
  { scalar_traits<T>::lowest() } -> std::same_as<double>;
  { scalar_traits<T>::highest() } -> std::same_as<double>;
  { scalar_traits<T>::default_tolerance() } -> std::same_as<double>;
  { scalar_traits<T>::zero_accumulator() } -> std::same_as<typename scalar_traits<T>::accumulator>;
  scalar_traits<T>::mac(acc, a, b);
  { scalar_traits<T>::round(acc) } -> std::same_as<T>;
  { scalar_traits<T>::is_finite(a) } -> std::same_as<bool>;
  T(0);
  { a + b } -> std::convertible_to<T>;
  { a - b } -> std::convertible_to<T>;
  { a* b } -> std::convertible_to<T>;
  { -a } -> std::convertible_to<T>;
  { a < b } -> std::convertible_to<bool>;
} &&
    // what exact conversion to and from the reference needs, per kind (reference.hpp)
    (scalar_traits<T>::kind != scalar_kind::binary_float ||
     requires {
       { scalar_traits<T>::precision_bits } -> std::convertible_to<int>;
     }) &&
    (scalar_traits<T>::kind != scalar_kind::fixed_point || requires(T a, double d) {
      { scalar_traits<T>::to_raw(a) } -> std::convertible_to<std::int64_t>;
      { scalar_traits<T>::fraction_bits() } -> std::convertible_to<int>;
      { scalar_traits<T>::from_floating(d) } -> std::same_as<T>;
    });

/// A sum of products through the type's multiply-accumulate: in fixed point every product is
/// exact in the wide accumulator and result() rounds once.
template <class T>
class dot_accumulator {
public:
  constexpr dot_accumulator& add_product(const T& a, const T& b) {
    scalar_traits<T>::mac(acc_, a, b);
    return *this;
  }
  /// Adds sum_i a[i] b[i] over n entries.
  constexpr dot_accumulator& add(const T* a, const T* b, int n) {
    for (int i = 0; i < n; ++i) scalar_traits<T>::mac(acc_, a[i], b[i]);
    return *this;
  }
  [[nodiscard]] constexpr T result() const { return scalar_traits<T>::round(acc_); }
  /// The exact sum so far, before its rounding into T.
  [[nodiscard]] constexpr const typename scalar_traits<T>::accumulator& sum() const { return acc_; }

private:
  typename scalar_traits<T>::accumulator acc_ = scalar_traits<T>::zero_accumulator();
};

/// sum_i a[i] b[i] over n entries (single rounding in fixed point).
template <class T>
constexpr T dot(const T* a, const T* b, int n) {
  return dot_accumulator<T>().add(a, b, n).result();
}

} // namespace qmpc
