#pragma once
// qmpc::fixed<I, F, Rounding, Overflow, Events>: a signed Q-format number, the type that target
// code runs.
//
// Value = raw * 2^-F with raw in [-2^(I+F), 2^(I+F) - 1]: I integer bits (sign not counted) and
// F fractional bits. Storage is the smallest of int16/int32/int64 holding 1 + I + F bits; the
// range is the format's, not the storage's. Every operation is an exact integer operation in a
// type twice as wide as the storage, followed by one rounding (the Rounding policy) and one range
// decision (the Overflow policy). Signed overflow never happens: products and quotients use the
// wide intermediate and wrapping is done in unsigned arithmetic.
//
// Portable: no heap, no exceptions, no I/O, no thread-local state. 16- and 32-bit storage need
// nothing wider than 64 bits; only 64-bit storage needs a 128-bit intermediate (host compilers).
// Events (saturation, wrap, division by zero, invalid operation) go to the Events policy: the
// default `uncounted` compiles them out; `counted_events` (fixed_events.hpp, host) counts them.

#include <qmpc/numerics/fixed_arith.hpp>

#include <array>
#include <cmath>
#include <compare>
#include <concepts>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace qmpc {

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
/// Clamp to the format's range.
struct saturate {
  static constexpr const char* name = "saturate";
};
/// Two's-complement wrap modulo 2^(1+I+F).
struct wrap {
  static constexpr const char* name = "wrap";
};
/// For tests: saturates like `saturate` and reports each overflow with its operands to the
/// event policy (which must record: counted_events).
struct checked {
  static constexpr const char* name = "checked";
};

template <class R>
concept rounding_policy = std::same_as<R, round_floor> || std::same_as<R, round_nearest> ||
    std::same_as<R, round_nearest_even>;
template <class O>
concept overflow_policy =
    std::same_as<O, saturate> || std::same_as<O, wrap> || std::same_as<O, checked>;

// ---- Event policies ------------------------------------------------------------------------
/// An overflow under the `checked` policy, with its operands.
struct overflow_event {
  const char* format;    ///< e.g. "q3.4:checked"
  const char* operation; ///< "+", "-", "*", "/", "neg", "from_double", "from_int", "convert", ...
  double lhs;            ///< operands as doubles (0 where an operand is not a number of the format)
  double rhs;
  std::int64_t lhs_raw; ///< operands as raw integers (0 where an operand is not fixed)
  std::int64_t rhs_raw;
  double exact_result; ///< the mathematically exact result that did not fit
};

template <class E>
concept event_policy = requires(const overflow_event& ev) {
  { E::records } -> std::convertible_to<bool>;
  E::saturation();
  E::wrap();
  E::division_by_zero();
  E::invalid();
  E::checked_overflow(ev);
};

/// No counting: what target code uses; every hook is empty and compiles away.
struct uncounted {
  static constexpr bool records = false;
  static constexpr void saturation() noexcept {}
  static constexpr void wrap() noexcept {}
  static constexpr void division_by_zero() noexcept {}
  static constexpr void invalid() noexcept {}
  static constexpr void checked_overflow(const overflow_event&) noexcept {}
};

template <int I, int F, rounding_policy R = round_nearest, overflow_policy O = saturate,
          event_policy E = uncounted>
class fixed;

namespace detail {

template <int Bits>
using storage_for =
    std::conditional_t<(Bits <= 16), std::int16_t,
                       std::conditional_t<(Bits <= 32), std::int32_t, std::int64_t>>;

/// "q15.16", with non-default policies appended ("q15.16:floor:wrap"), as a constant.
template <int I, int F, class R, class O>
struct fixed_name {
  static constexpr std::array<char, 32> text = [] {
    std::array<char, 32> s{};
    std::size_t n = 0;
    const auto put_int = [&](int v) {
      char digits[4] = {};
      int k = 0;
      do {
        digits[k++] = static_cast<char>('0' + v % 10);
        v /= 10;
      } while (v > 0);
      while (k > 0) s[n++] = digits[--k];
    };
    const auto put = [&](const char* t) {
      while (*t != '\0') s[n++] = *t++;
    };
    s[n++] = 'q';
    put_int(I);
    s[n++] = '.';
    put_int(F);
    if (!std::same_as<R, round_nearest>) {
      s[n++] = ':';
      put(R::name);
    }
    if (!std::same_as<O, saturate>) {
      s[n++] = ':';
      put(O::name);
    }
    return s;
  }();
};

template <class T, class U>
inline constexpr bool dependent_false = false;

} // namespace detail

template <int I, int F, rounding_policy R, overflow_policy O, event_policy E>
class fixed {
  static_assert(I >= 0, "fixed<I, F>: the integer bit count I must be >= 0");
  static_assert(F >= 0, "fixed<I, F>: the fractional bit count F must be >= 0");
  static_assert(1 + I + F <= 64, "fixed<I, F>: 1 + I + F bits must fit in 64-bit storage");
  static_assert(1 + I + F <= 32 || detail::has_int128,
                "fixed<I, F> with 64-bit storage (1 + I + F > 32) needs a 128-bit integer, which "
                "this compiler lacks: use a format of at most 32 bits on this target");
  static_assert(!std::same_as<O, checked> || E::records,
                "fixed<I, F, R, checked>: the checked overflow policy reports every overflow "
                "with its operands; give it an event policy that records them "
                "(qmpc::counted_events from <qmpc/numerics/fixed_events.hpp>)");

public:
  using rep = detail::storage_for<1 + I + F>;
  using wide = detail::wider_t<rep>; // twice the storage: exact products and shifted dividends
  using rounding = R;
  using overflow = O;
  using events = E;
  static constexpr int integer_bits = I;
  static constexpr int fraction_bits = F;
  static constexpr int total_bits = 1 + I + F;
  static constexpr wide max_raw = static_cast<wide>((static_cast<wide>(1) << (I + F)) - 1);
  static constexpr wide min_raw = static_cast<wide>(-(static_cast<wide>(1) << (I + F)));

  constexpr fixed() noexcept = default;

  /// From a double, rounded per R; out of range follows O; NaN gives 0 and an `invalid` event.
  explicit fixed(double x) noexcept : raw_(from_floating(x).raw_) {}
  explicit fixed(float x) noexcept : fixed(static_cast<double>(x)) {}

  /// From an integer, exact when in range; otherwise follows O.
  template <std::integral Int>
  explicit constexpr fixed(Int x) noexcept {
    if (detail::integer_fits(x, I)) {
      raw_ =
          static_cast<rep>(static_cast<wide>(static_cast<wide>(x) * (static_cast<wide>(1) << F)));
      return;
    }
    const bool negative = x < Int{0};
    // the exact value x 2^F modulo 2^64, for wrap (2^(1+I+F) divides 2^64)
    const std::uint64_t modular = static_cast<std::uint64_t>(x) << F;
    raw_ = out_of_range(negative, modular, "from_int", static_cast<double>(x), 0.0, 0, 0,
                        static_cast<double>(x));
  }

  /// Explicit conversion from another format: rounded per this type's R, range per this type's O.
  template <int I2, int F2, class R2, class O2, class E2>
  requires(!std::same_as<fixed<I2, F2, R2, O2, E2>, fixed>) explicit constexpr fixed(
      const fixed<I2, F2, R2, O2, E2>& other) noexcept {
    const auto v = static_cast<std::int64_t>(other.raw());
    if constexpr (F >= F2) {
      constexpr int s = F - F2;
      // exact when |v| 2^s fits the format: v >= min_raw / 2^s and v <= max_raw / 2^s
      constexpr std::int64_t hi = static_cast<std::int64_t>(max_raw >> s);
      constexpr std::int64_t lo = static_cast<std::int64_t>(min_raw >> s);
      if (v >= lo && v <= hi) {
        raw_ = static_cast<rep>(static_cast<std::uint64_t>(v) << s);
      } else {
        raw_ = out_of_range(v < 0, static_cast<std::uint64_t>(v) << s, "convert",
                            static_cast<double>(other), 0.0, v, 0,
                            std::ldexp(static_cast<double>(v), -F2));
      }
    } else {
      const std::int64_t r = detail::round_shift<R>(v, F2 - F);
      raw_ = finish(r, "convert", static_cast<double>(other), 0.0, v, 0);
    }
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
  [[nodiscard]] static double resolution() noexcept { return std::ldexp(1.0, -F); }
  /// The canonical name, as the command line spells it: "q15.16", "q7.24:floor".
  [[nodiscard]] static constexpr const char* format_name() noexcept {
    return detail::fixed_name<I, F, R, O>::text.data();
  }

  /// To double: exact when 1 + I + F <= 53 bits, otherwise rounded to 53 bits per R.
  explicit operator double() const noexcept {
    return detail::raw_to_double<R>(static_cast<std::int64_t>(raw_), F);
  }
  explicit operator float() const noexcept {
    return static_cast<float>(static_cast<double>(*this));
  }

  /// Rounds a floating value x (double or a Boost.Multiprecision number) into this format.
  template <class Fl>
  [[nodiscard]] static fixed from_floating(const Fl& x) noexcept {
    using std::floor;
    using std::fmod;
    using std::isinf;
    using std::isnan;
    using std::ldexp;
    if (isnan(x)) {
      E::invalid();
      return fixed{};
    }
    const double xd = static_cast<double>(x);
    if (isinf(x)) { // infinity cannot wrap: it saturates under every policy, counted as O's event
      if constexpr (std::same_as<O, wrap>) {
        E::wrap();
        return x > 0 ? highest() : lowest();
      } else {
        return from_raw(
            finish(x > 0 ? static_cast<wide>(max_raw + 1) : static_cast<wide>(min_raw - 1),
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
    wide v = 0;
    if constexpr (total_bits <= 32) {
      v = static_cast<wide>(detail::small_integer_to_int64(fl)); // |fl| <= 2^32: exact
    } else {
      // |fl| <= 2^64: split it so that each half converts exactly to int64
      const Fl hi = floor(ldexp(fl, -32));
      const Fl lo = fl - ldexp(hi, 32);
      v = static_cast<wide>(static_cast<wide>(detail::small_integer_to_int64(hi)) *
                                (static_cast<wide>(1) << 32) +
                            static_cast<wide>(detail::small_integer_to_int64(lo)));
    }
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
    return from_raw(finish(static_cast<wide>(static_cast<wide>(a.raw_) + b.raw_), "+", a, b));
  }
  friend constexpr fixed operator-(fixed a, fixed b) noexcept {
    return from_raw(finish(static_cast<wide>(static_cast<wide>(a.raw_) - b.raw_), "-", a, b));
  }
  friend constexpr fixed operator*(fixed a, fixed b) noexcept {
    const wide p = detail::mul_wide(a.raw_, b.raw_);
    return from_raw(finish(detail::round_shift<R>(p, F), "*", a, b));
  }
  /// Division by zero saturates toward the sign of the dividend (0 / 0 = 0) and is counted.
  friend constexpr fixed operator/(fixed a, fixed b) noexcept {
    if (b.raw_ == 0) {
      E::division_by_zero();
      return a.raw_ > 0 ? highest() : (a.raw_ < 0 ? lowest() : fixed{});
    }
    // (a << F) needs 1 + I + 2F bits, which the wide type holds.
    const wide n = static_cast<wide>(static_cast<wide>(a.raw_) * (static_cast<wide>(1) << F));
    return from_raw(finish(detail::round_div<R>(n, static_cast<wide>(b.raw_)), "/", a, b));
  }
  constexpr fixed operator-() const noexcept {
    return from_raw(finish(static_cast<wide>(-static_cast<wide>(raw_)), "neg", *this, fixed{}));
  }
  constexpr fixed operator+() const noexcept { return *this; }
  constexpr fixed& operator+=(fixed b) noexcept { return *this = *this + b; }
  constexpr fixed& operator-=(fixed b) noexcept { return *this = *this - b; }
  constexpr fixed& operator*=(fixed b) noexcept { return *this = *this * b; }
  constexpr fixed& operator/=(fixed b) noexcept { return *this = *this / b; }

  friend constexpr bool operator==(fixed a, fixed b) noexcept { return a.raw_ == b.raw_; }
  friend constexpr auto operator<=>(fixed a, fixed b) noexcept { return a.raw_ <=> b.raw_; }

  /// Applies the overflow policy to an exact raw result v; `forced` marks a value already known
  /// to be out of range (reduced before it got here).
  /// W is any signed integer type at least as wide as the storage.
  template <class W>
  static constexpr rep finish(W v, const char* op, double lhs, double rhs, std::int64_t lhs_raw,
                              std::int64_t rhs_raw, bool forced = false) noexcept {
    static_assert(sizeof(W) >= sizeof(rep));
    if constexpr (std::same_as<O, wrap>) {
      const W r = detail::wrap_to_bits<W>(v, total_bits);
      if (r != v || forced) E::wrap();
      return static_cast<rep>(r);
    } else {
      if (v >= static_cast<W>(min_raw) && v <= static_cast<W>(max_raw) && !forced)
        return static_cast<rep>(v);
      if constexpr (std::same_as<O, checked>) {
        E::checked_overflow(
            {format_name(), op, lhs, rhs, lhs_raw, rhs_raw, detail::wide_to_double(v, F)});
      } else {
        (void)op, (void)lhs, (void)rhs, (void)lhs_raw, (void)rhs_raw;
        E::saturation();
      }
      return static_cast<rep>(v > 0 ? max_raw : min_raw);
    }
  }

private:
  static constexpr rep finish(wide v, const char* op, fixed a, fixed b) noexcept {
    if constexpr (std::same_as<O, checked>) {
      return finish(v, op, static_cast<double>(a), static_cast<double>(b), a.raw_, b.raw_);
    } else {
      return finish(v, op, 0.0, 0.0, 0, 0);
    }
  }

  /// A result known to be out of range: `modular` is its exact raw value modulo 2^64 (used by
  /// wrap), `negative` its sign (used by saturation).
  static constexpr rep out_of_range(bool negative, std::uint64_t modular, const char* op,
                                    double lhs, double rhs, std::int64_t lhs_raw,
                                    std::int64_t rhs_raw, double exact) noexcept {
    if constexpr (std::same_as<O, wrap>) {
      (void)negative, (void)op, (void)lhs, (void)rhs, (void)lhs_raw, (void)rhs_raw, (void)exact;
      E::wrap();
      return static_cast<rep>(
          detail::wrap_to_bits<std::int64_t>(static_cast<std::int64_t>(modular), total_bits));
    } else {
      (void)modular;
      if constexpr (std::same_as<O, checked>) {
        E::checked_overflow({format_name(), op, lhs, rhs, lhs_raw, rhs_raw, exact});
      } else {
        (void)op, (void)lhs, (void)rhs, (void)lhs_raw, (void)rhs_raw, (void)exact;
        E::saturation();
      }
      return static_cast<rep>(negative ? min_raw : max_raw);
    }
  }

  rep raw_ = 0;
};

// ---- operands of two different formats ------------------------------------------------------
// They never mix implicitly: the result's format, rounding and range would be a silent choice.
// These overloads exist only to say so when someone tries.
namespace detail {
template <class A, class B>
concept different_formats = !std::same_as<A, B>;
} // namespace detail

template <int I1, int F1, class R1, class O1, class E1, int I2, int F2, class R2, class O2,
          class E2>
requires detail::different_formats<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>
void operator+(fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>) {
  static_assert(detail::dependent_false<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>,
                "qmpc::fixed: operands of two different Q formats do not mix implicitly; "
                "convert one explicitly, e.g. fixed<15, 16>(b)");
}
template <int I1, int F1, class R1, class O1, class E1, int I2, int F2, class R2, class O2,
          class E2>
requires detail::different_formats<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>
void operator-(fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>) {
  static_assert(detail::dependent_false<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>,
                "qmpc::fixed: operands of two different Q formats do not mix implicitly; "
                "convert one explicitly, e.g. fixed<15, 16>(b)");
}
template <int I1, int F1, class R1, class O1, class E1, int I2, int F2, class R2, class O2,
          class E2>
requires detail::different_formats<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>
void operator*(fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>) {
  static_assert(detail::dependent_false<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>,
                "qmpc::fixed: operands of two different Q formats do not mix implicitly; "
                "convert one explicitly, e.g. fixed<15, 16>(b)");
}
template <int I1, int F1, class R1, class O1, class E1, int I2, int F2, class R2, class O2,
          class E2>
requires detail::different_formats<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>
void operator/(fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>) {
  static_assert(detail::dependent_false<fixed<I1, F1, R1, O1, E1>, fixed<I2, F2, R2, O2, E2>>,
                "qmpc::fixed: operands of two different Q formats do not mix implicitly; "
                "convert one explicitly, e.g. fixed<15, 16>(b)");
}

// ---- functions found by argument-dependent lookup (Eigen uses these) -------------------------
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> abs(fixed<I, F, R, O, E> x) noexcept {
  return x.raw() < 0 ? -x : x;
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> abs2(fixed<I, F, R, O, E> x) noexcept {
  return x * x;
}
/// sqrt rounded per R; a negative argument gives 0 and an `invalid` event.
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> sqrt(fixed<I, F, R, O, E> x) noexcept {
  using T = fixed<I, F, R, O, E>;
  if (x.raw() < 0) {
    E::invalid();
    return T{};
  }
  // sqrt(raw 2^-F) = sqrt(raw 2^F) 2^-F; raw 2^F needs at most 2 (1 + I + F) - 1 bits
  using U = detail::unsigned_t<typename T::wide>;
  const U n = static_cast<U>(static_cast<U>(x.raw()) << F);
  U r = detail::isqrt(n);
  if constexpr (!std::same_as<R, round_floor>) {
    if (n - r * r > r) ++r; // n >= r^2 + r + 1 means sqrt(n) > r + 1/2 (no ties for integers)
  }
  return T::from_raw(T::finish(static_cast<typename T::wide>(r), "sqrt", 0.0, 0.0, 0, 0));
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> min(fixed<I, F, R, O, E> a, fixed<I, F, R, O, E> b) noexcept {
  return b < a ? b : a;
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> max(fixed<I, F, R, O, E> a, fixed<I, F, R, O, E> b) noexcept {
  return a < b ? b : a;
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> floor(fixed<I, F, R, O, E> x) noexcept {
  using T = fixed<I, F, R, O, E>;
  // (raw >> F) << F clears the fraction; the left shift of a negative value is exact (C++20)
  return T::from_raw(static_cast<typename T::rep>(static_cast<std::int64_t>(
      static_cast<std::uint64_t>(static_cast<std::int64_t>(x.raw()) >> F) << F)));
}
template <int I, int F, class R, class O, class E>
constexpr bool isfinite(fixed<I, F, R, O, E>) noexcept {
  return true;
}
template <int I, int F, class R, class O, class E>
constexpr bool isnan(fixed<I, F, R, O, E>) noexcept {
  return false;
}
template <int I, int F, class R, class O, class E>
constexpr bool isinf(fixed<I, F, R, O, E>) noexcept {
  return false;
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> real(fixed<I, F, R, O, E> x) noexcept {
  return x;
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> imag(fixed<I, F, R, O, E>) noexcept {
  return {};
}
template <int I, int F, class R, class O, class E>
constexpr fixed<I, F, R, O, E> conj(fixed<I, F, R, O, E> x) noexcept {
  return x;
}

} // namespace qmpc

template <int I, int F, class R, class O, class E>
class std::numeric_limits<qmpc::fixed<I, F, R, O, E>> {
  using T = qmpc::fixed<I, F, R, O, E>;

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
