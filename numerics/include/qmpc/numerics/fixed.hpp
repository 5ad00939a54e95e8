#pragma once
// qmpc::fixed<I, F, Rounding, Overflow>: a signed Q-format number.
//
// Value = raw * 2^-F with raw in [-2^(I+F), 2^(I+F) - 1]: I integer bits (sign not counted) and
// F fractional bits. Storage is the smallest of int16/int32/int64 holding 1 + I + F bits; the
// range is the format's, not the storage's. Every operation is an exact integer operation in a
// wider type followed by one rounding (the Rounding policy) and one range decision (the Overflow
// policy). Signed overflow never happens: products and quotients use a wider intermediate and
// wrapping is done in unsigned arithmetic. Every saturation, wrap, division by zero and invalid
// operation is counted per thread (fixed_events.hpp).

#include <qmpc/numerics/fixed_events.hpp>

#include <bit>
#include <cmath>
#include <compare>
#include <concepts>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

namespace qmpc {

__extension__ using int128 = __int128;
__extension__ using uint128 = unsigned __int128;

// ---- Rounding policies ---------------------------------------------------------------------
/// Truncation toward minus infinity (an arithmetic shift right).
struct round_floor {
  static constexpr const char* name = "floor";
};
/// Round to nearest, ties toward plus infinity (add half an LSB, then shift: the cheap target
/// form).
struct round_nearest {
  static constexpr const char* name = "nearest";
};
/// Round to nearest, ties to even.
struct round_nearest_even {
  static constexpr const char* name = "even";
};

// ---- Overflow policies ---------------------------------------------------------------------
/// Clamp to the format's range; each clamp is counted.
struct saturate {
  static constexpr const char* name = "saturate";
};
/// Two's-complement wrap modulo 2^(1+I+F); each wrap is counted.
struct wrap {
  static constexpr const char* name = "wrap";
};
/// For tests: saturates like `saturate`, counts, and records the first overflow with operands.
struct checked {
  static constexpr const char* name = "checked";
};

template <class R>
concept rounding_policy = std::same_as<R, round_floor> || std::same_as<R, round_nearest> ||
    std::same_as<R, round_nearest_even>;
template <class O>
concept overflow_policy =
    std::same_as<O, saturate> || std::same_as<O, wrap> || std::same_as<O, checked>;

namespace detail {

template <int Bits>
using storage_for =
    std::conditional_t<(Bits <= 16), std::int16_t,
                       std::conditional_t<(Bits <= 32), std::int32_t, std::int64_t>>;

template <class S>
struct wider;
template <>
struct wider<std::int16_t> {
  using type = std::int32_t;
};
template <>
struct wider<std::int32_t> {
  using type = std::int64_t;
};
template <>
struct wider<std::int64_t> {
  using type = int128;
};

// __int128 is not an integral type for the standard library in strict C++20 mode.
template <class W>
struct unsigned_of;
template <>
struct unsigned_of<std::int32_t> {
  using type = std::uint32_t;
};
template <>
struct unsigned_of<std::int64_t> {
  using type = std::uint64_t;
};
template <>
struct unsigned_of<int128> {
  using type = uint128;
};

/// v / 2^s rounded per R (s >= 0). Right shift of a negative value is arithmetic in C++20.
template <class R, class W>
constexpr W round_shift(W v, int s) noexcept {
  if (s <= 0) return v;
  const W q = v >> s;
  if constexpr (std::same_as<R, round_floor>) {
    return q;
  } else {
    const W rem = v - static_cast<W>(q * (static_cast<W>(1) << s)); // in [0, 2^s)
    const W half = static_cast<W>(1) << (s - 1);
    if constexpr (std::same_as<R, round_nearest>) {
      return rem >= half ? static_cast<W>(q + 1) : q;
    } else {
      const bool up = rem > half || (rem == half && (q & 1) != 0);
      return up ? static_cast<W>(q + 1) : q;
    }
  }
}

/// n / d rounded per R, for d != 0; n and d leave headroom for negation.
template <class R, class W>
constexpr W round_div(W n, W d) noexcept {
  if (d < 0) {
    n = static_cast<W>(-n);
    d = static_cast<W>(-d);
  }
  W q = static_cast<W>(n / d);
  W r = static_cast<W>(n % d);
  if (r < 0) { // make q the floor and r the non-negative remainder
    q = static_cast<W>(q - 1);
    r = static_cast<W>(r + d);
  }
  if constexpr (std::same_as<R, round_floor>) {
    return q;
  } else if constexpr (std::same_as<R, round_nearest>) {
    return static_cast<W>(2 * r) >= d ? static_cast<W>(q + 1) : q;
  } else {
    const W twice = static_cast<W>(2 * r);
    const bool up = twice > d || (twice == d && (q & 1) != 0);
    return up ? static_cast<W>(q + 1) : q;
  }
}

/// floor(sqrt(x)) for x >= 0, digit by digit.
constexpr uint128 isqrt(uint128 x) noexcept {
  if (x == 0) return 0;
  const auto hi = static_cast<std::uint64_t>(x >> 64);
  const int width = hi != 0 ? 64 + static_cast<int>(std::bit_width(hi))
                            : static_cast<int>(std::bit_width(static_cast<std::uint64_t>(x)));
  uint128 bit = static_cast<uint128>(1) << ((width - 1) & ~1); // largest power of 4 <= x
  uint128 r = 0;
  while (bit != 0) {
    if (x >= r + bit) {
      x -= r + bit;
      r = (r >> 1) + bit;
    } else {
      r >>= 1;
    }
    bit >>= 2;
  }
  return r;
}

inline void count_invalid() noexcept { ++tls_fixed_events.counts.invalid; }
inline void count_division_by_zero() noexcept { ++tls_fixed_events.counts.divisions_by_zero; }

} // namespace detail

template <int I, int F, rounding_policy R = round_nearest, overflow_policy O = saturate>
class fixed;

template <class T>
struct is_fixed : std::false_type {};
template <int I, int F, class R, class O>
struct is_fixed<fixed<I, F, R, O>> : std::true_type {};
template <class T>
inline constexpr bool is_fixed_v = is_fixed<T>::value;

template <int I, int F, rounding_policy R, overflow_policy O>
class fixed {
  static_assert(I >= 0, "fixed<I, F>: the integer bit count I must be >= 0");
  static_assert(F >= 0, "fixed<I, F>: the fractional bit count F must be >= 0");
  static_assert(1 + I + F <= 64, "fixed<I, F>: 1 + I + F bits must fit in 64-bit storage");

public:
  using rep = detail::storage_for<1 + I + F>;
  using wide = typename detail::wider<rep>::type;
  using rounding = R;
  using overflow = O;
  static constexpr int integer_bits = I;
  static constexpr int fraction_bits = F;
  static constexpr int total_bits = 1 + I + F;
  static constexpr wide max_raw = (static_cast<wide>(1) << (I + F)) - 1;
  static constexpr wide min_raw = -(static_cast<wide>(1) << (I + F));

  constexpr fixed() noexcept = default;

  /// From a double, rounded per R; out of range follows O; NaN gives 0 and an `invalid` event.
  explicit fixed(double x) noexcept : raw_(from_floating(x).raw_) {}
  explicit fixed(float x) noexcept : fixed(static_cast<double>(x)) {}

  /// From an integer, exact when in range; otherwise follows O.
  template <std::integral Int>
  explicit constexpr fixed(Int x) noexcept {
    if constexpr (std::is_unsigned_v<Int> && sizeof(Int) >= sizeof(std::int64_t)) {
      if (x > static_cast<Int>(std::numeric_limits<std::int64_t>::max())) {
        // Far out of range: wrap modulo 2^128 (a multiple of 2^(1+I+F)) or saturate.
        const int128 v = std::same_as<O, wrap> ? static_cast<int128>(static_cast<uint128>(x) << F)
                                               : static_cast<int128>(max_raw) + 1;
        raw_ = finish(v, "from_int", static_cast<double>(x), 0.0, 0, 0, true);
        return;
      }
    }
    raw_ = finish(static_cast<int128>(x) * (static_cast<int128>(1) << F), "from_int",
                  static_cast<double>(x), 0.0, 0, 0);
  }

  /// Explicit conversion from another format: rounded per this type's R, range per this type's O.
  template <int I2, int F2, class R2, class O2>
  requires(!std::same_as<fixed<I2, F2, R2, O2>, fixed>) explicit constexpr fixed(
      const fixed<I2, F2, R2, O2>& other) noexcept {
    const auto v = static_cast<int128>(other.raw());
    int128 scaled = 0;
    if constexpr (F >= F2) {
      scaled = v * (static_cast<int128>(1) << (F - F2)); // |v| < 2^63, F - F2 < 64: fits
    } else {
      scaled = detail::round_shift<R>(v, F2 - F);
    }
    raw_ = finish(scaled, "convert", static_cast<double>(other), 0.0, other.raw(), 0);
  }

  [[nodiscard]] static constexpr fixed from_raw(rep r) noexcept {
    fixed f;
    f.raw_ = r;
    return f;
  }
  [[nodiscard]] constexpr rep raw() const noexcept { return raw_; }

  [[nodiscard]] static constexpr fixed lowest() noexcept {
    return from_raw(static_cast<rep>(min_raw));
  }
  [[nodiscard]] static constexpr fixed highest() noexcept {
    return from_raw(static_cast<rep>(max_raw));
  }
  [[nodiscard]] static constexpr fixed lsb() noexcept { return from_raw(1); }
  [[nodiscard]] static constexpr double resolution() noexcept {
    return 1.0 / static_cast<double>(static_cast<uint128>(1) << F);
  }

  /// To double: exact when 1 + I + F <= 53 bits, otherwise rounded to 53 bits per R.
  explicit operator double() const noexcept {
    const auto v = static_cast<std::int64_t>(raw_);
    const std::uint64_t mag = v < 0 ? static_cast<std::uint64_t>(0) - static_cast<std::uint64_t>(v)
                                    : static_cast<std::uint64_t>(v);
    const int width = static_cast<int>(std::bit_width(mag));
    if (width <= 53) return std::ldexp(static_cast<double>(v), -F);
    const int s = width - 53;
    const auto m = detail::round_shift<R>(static_cast<int128>(v), s); // at most 54 bits
    return std::ldexp(static_cast<double>(static_cast<std::int64_t>(m)), s - F);
  }
  explicit operator float() const noexcept {
    return static_cast<float>(static_cast<double>(*this));
  }

  /// Rounds a floating value x (double or a Boost.Multiprecision number) into this format.
  template <class Fl>
  [[nodiscard]] static fixed from_floating(const Fl& x) noexcept {
    using std::floor;
    using std::fmod;
    using std::isnan;
    using std::ldexp;
    if (isnan(x)) {
      detail::count_invalid();
      return fixed{};
    }
    const double xd = static_cast<double>(x);
    using std::isinf;
    if (isinf(x)) { // infinity cannot wrap: it saturates under every policy, counted as O's event
      if constexpr (std::same_as<O, wrap>) {
        ++detail::tls_fixed_events.counts.wraps;
        return x > 0 ? highest() : lowest();
      } else {
        return from_raw(
            finish(x > 0 ? static_cast<int128>(max_raw) + 1 : static_cast<int128>(min_raw) - 1,
                   "from_double", xd, 0.0, 0, 0, true));
      }
    }
    // Far out of range: reduce in value units first (x 2^F may not even be finite). The
    // reduction is by a multiple of 2^(1+I) = 2^(1+I+F) LSB, so it keeps the fraction exact.
    const Fl value_limit = ldexp(Fl(1), 1 + I);
    Fl xr = x;
    bool forced = false;
    if (xr >= value_limit || xr <= -value_limit) {
      forced = true;
      if constexpr (std::same_as<O, wrap>) {
        xr = fmod(xr, value_limit); // exact, and congruent modulo 2^(1+I)
      } else {
        xr = xr > 0 ? value_limit : -value_limit;
      }
    }
    const Fl scaled = ldexp(xr, F);
    const Fl fl = floor(scaled);
    const Fl frac = scaled - fl;
    // |fl| <= 2^64: split it so that each half converts exactly to int64.
    const Fl hi = floor(ldexp(fl, -32));
    const Fl lo = fl - ldexp(hi, 32);
    int128 v = static_cast<int128>(static_cast<std::int64_t>(hi)) * (static_cast<int128>(1) << 32) +
               static_cast<int128>(static_cast<std::int64_t>(lo));
    if constexpr (std::same_as<R, round_nearest>) {
      if (frac >= Fl(0.5)) ++v;
    } else if constexpr (std::same_as<R, round_nearest_even>) {
      if (frac > Fl(0.5) || (frac == Fl(0.5) && (v & 1) != 0)) ++v;
    }
    fixed out;
    out.raw_ = finish(v, "from_double", xd, 0.0, 0, 0, forced);
    return out;
  }

  // ---- arithmetic ----------------------------------------------------------------------------
  friend constexpr fixed operator+(fixed a, fixed b) noexcept {
    return from_raw(finish(static_cast<int128>(a.raw_) + b.raw_, "+", a, b));
  }
  friend constexpr fixed operator-(fixed a, fixed b) noexcept {
    return from_raw(finish(static_cast<int128>(a.raw_) - b.raw_, "-", a, b));
  }
  friend constexpr fixed operator*(fixed a, fixed b) noexcept {
    const wide p = static_cast<wide>(static_cast<wide>(a.raw_) * static_cast<wide>(b.raw_));
    return from_raw(finish(static_cast<int128>(detail::round_shift<R>(p, F)), "*", a, b));
  }
  /// Division by zero saturates toward the sign of the dividend (0 / 0 = 0) and is counted.
  friend fixed operator/(fixed a, fixed b) noexcept {
    if (b.raw_ == 0) {
      detail::count_division_by_zero();
      return a.raw_ > 0 ? highest() : (a.raw_ < 0 ? lowest() : fixed{});
    }
    // (a << F) needs 1 + I + 2F bits, which the wide type holds.
    const wide n = static_cast<wide>(static_cast<wide>(a.raw_) * (static_cast<wide>(1) << F));
    return from_raw(
        finish(static_cast<int128>(detail::round_div<R>(n, static_cast<wide>(b.raw_))), "/", a, b));
  }
  constexpr fixed operator-() const noexcept {
    return from_raw(finish(-static_cast<int128>(raw_), "neg", *this, fixed{}));
  }
  constexpr fixed operator+() const noexcept { return *this; }
  constexpr fixed& operator+=(fixed b) noexcept { return *this = *this + b; }
  constexpr fixed& operator-=(fixed b) noexcept { return *this = *this - b; }
  constexpr fixed& operator*=(fixed b) noexcept { return *this = *this * b; }
  fixed& operator/=(fixed b) noexcept { return *this = *this / b; }

  friend constexpr bool operator==(fixed a, fixed b) noexcept { return a.raw_ == b.raw_; }
  friend constexpr auto operator<=>(fixed a, fixed b) noexcept { return a.raw_ <=> b.raw_; }

  /// Applies the overflow policy to an exact raw result v; `forced` marks a value already known
  /// to be out of range (reduced before it got here).
  static constexpr rep finish(int128 v, const char* op, double lhs, double rhs,
                              std::int64_t lhs_raw, std::int64_t rhs_raw,
                              bool forced = false) noexcept {
    if constexpr (std::same_as<O, wrap>) {
      const auto mask = (static_cast<uint128>(1) << total_bits) - 1;
      const auto sign = static_cast<uint128>(1) << (total_bits - 1);
      const uint128 u = static_cast<uint128>(v) & mask;
      const auto r = static_cast<int128>(u & (mask >> 1)) - static_cast<int128>(u & sign);
      if (r != v || forced) ++detail::tls_fixed_events.counts.wraps;
      return static_cast<rep>(r);
    } else {
      if (v >= static_cast<int128>(min_raw) && v <= static_cast<int128>(max_raw) && !forced)
        return static_cast<rep>(v);
      if constexpr (std::same_as<O, checked>) {
        auto& ev = detail::tls_fixed_events;
        ++ev.counts.checked_overflows;
        if (!ev.first_overflow.present) {
          ev.first_overflow = {
              true, format_name(), op,      lhs,
              rhs,  lhs_raw,       rhs_raw, std::ldexp(static_cast<double>(v), -F)};
        }
      } else {
        (void)op, (void)lhs, (void)rhs, (void)lhs_raw, (void)rhs_raw;
        ++detail::tls_fixed_events.counts.saturations;
      }
      return static_cast<rep>(v > 0 ? max_raw : min_raw);
    }
  }

  /// "q15.16", with non-default policies appended: "q15.16:floor:wrap".
  [[nodiscard]] static std::string format_name() {
    std::string s(1, 'q');
    s.append(std::to_string(I)).append(1, '.').append(std::to_string(F));
    if constexpr (!std::same_as<R, round_nearest>) s.append(1, ':').append(R::name);
    if constexpr (!std::same_as<O, saturate>) s.append(1, ':').append(O::name);
    return s;
  }

private:
  static constexpr rep finish(int128 v, const char* op, fixed a, fixed b) noexcept {
    if constexpr (std::same_as<O, checked>) {
      return finish(v, op, static_cast<double>(a), static_cast<double>(b), a.raw_, b.raw_);
    } else {
      return finish(v, op, 0.0, 0.0, 0, 0);
    }
  }

  rep raw_ = 0;
};

// ---- functions found by argument-dependent lookup (Eigen uses these) -------------------------
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> abs(fixed<I, F, R, O> x) noexcept {
  return x.raw() < 0 ? -x : x;
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> abs2(fixed<I, F, R, O> x) noexcept {
  return x * x;
}
/// sqrt rounded per R; a negative argument gives 0 and an `invalid` event.
template <int I, int F, class R, class O>
fixed<I, F, R, O> sqrt(fixed<I, F, R, O> x) noexcept {
  using T = fixed<I, F, R, O>;
  if (x.raw() < 0) {
    detail::count_invalid();
    return T{};
  }
  // sqrt(raw 2^-F) = sqrt(raw 2^F) 2^-F; raw 2^F needs at most 63 + 63 bits.
  const uint128 n = static_cast<uint128>(x.raw()) << F;
  uint128 r = detail::isqrt(n);
  if constexpr (!std::same_as<R, round_floor>) {
    if (n - r * r > r) ++r; // n >= r^2 + r + 1 means sqrt(n) > r + 1/2 (no ties for integers)
  }
  return T::from_raw(T::finish(static_cast<int128>(r), "sqrt", 0.0, 0.0, 0, 0));
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> min(fixed<I, F, R, O> a, fixed<I, F, R, O> b) noexcept {
  return b < a ? b : a;
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> max(fixed<I, F, R, O> a, fixed<I, F, R, O> b) noexcept {
  return a < b ? b : a;
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> floor(fixed<I, F, R, O> x) noexcept {
  using T = fixed<I, F, R, O>;
  if constexpr (F == 0) return x;
  return T::from_raw(
      static_cast<typename T::rep>((x.raw() >> F) * (static_cast<std::int64_t>(1) << F)));
}
template <int I, int F, class R, class O>
constexpr bool isfinite(fixed<I, F, R, O>) noexcept {
  return true;
}
template <int I, int F, class R, class O>
constexpr bool isnan(fixed<I, F, R, O>) noexcept {
  return false;
}
template <int I, int F, class R, class O>
constexpr bool isinf(fixed<I, F, R, O>) noexcept {
  return false;
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> real(fixed<I, F, R, O> x) noexcept {
  return x;
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> imag(fixed<I, F, R, O>) noexcept {
  return {};
}
template <int I, int F, class R, class O>
constexpr fixed<I, F, R, O> conj(fixed<I, F, R, O> x) noexcept {
  return x;
}

} // namespace qmpc

template <int I, int F, class R, class O>
class std::numeric_limits<qmpc::fixed<I, F, R, O>> {
  using T = qmpc::fixed<I, F, R, O>;

public:
  static constexpr bool is_specialized = true;
  static constexpr bool is_signed = true;
  static constexpr bool is_integer = false;
  static constexpr bool is_exact = true;
  static constexpr bool has_infinity = false;
  static constexpr bool has_quiet_NaN = false;
  static constexpr bool has_signaling_NaN = false;
  static constexpr bool is_bounded = true;
  static constexpr bool is_modulo = std::same_as<O, qmpc::wrap>;
  static constexpr int radix = 2;
  static constexpr int digits = I + F;
  static constexpr int digits10 = (I + F) * 30103 / 100000;
  static constexpr int max_digits10 = digits10 + 2;
  static constexpr int min_exponent = 0;
  static constexpr int max_exponent = 0;
  static constexpr T min() noexcept { return T::lsb(); } // smallest positive value
  static constexpr T max() noexcept { return T::highest(); }
  static constexpr T lowest() noexcept { return T::lowest(); }
  static constexpr T epsilon() noexcept { return T::lsb(); }
  // Half an LSB is not representable; one LSB bounds the rounding error of every policy.
  static constexpr T round_error() noexcept { return T::lsb(); }
  // No infinity: the largest value stands in for it (has_infinity is false).
  static constexpr T infinity() noexcept { return T::highest(); }
  static constexpr T quiet_NaN() noexcept { return T{}; }
  static constexpr T signaling_NaN() noexcept { return T{}; }
  static constexpr T denorm_min() noexcept { return T::lsb(); }
};
