#pragma once
// Host side: qvalue, the run-time twin of fixed<I, F, R, O, counted_events>, so that analysis
// can run any Q format a user names without compiling a type for it.
//
// The format is not in the type: a qformat_scope installs one on the current thread and every
// qvalue operation on that thread computes in it. Each operation is the exact integer result (in
// 128 bits) followed by the format's rounding and range decision, through the same primitives
// (fixed_arith.hpp) as the typed fixed; the accumulator of a multiply-accumulate has the width
// the typed one has (64 bits for 16- and 32-bit storage, 128 for 64-bit). Events are counted in
// the same per-thread counters as counted_events. Tests show the two bit-identical, operation
// by operation and over whole closed loops.

#include <qmpc/numerics/fixed_arith.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/numerics/scalar_traits.hpp>

#include <Eigen/Core>

#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstdlib>
#include <string>

#if !defined(QMPC_HAS_INT128)
#error "qvalue (host analysis of any Q format) needs a 128-bit integer type"
#endif

namespace qmpc {

/// The run-time description of a typed format fixed<I, F, R, O, E>.
template <class T>
qformat format_of() {
  using R = typename T::rounding;
  using O = typename T::overflow;
  const rounding_mode r = std::same_as<R, round_floor>     ? rounding_mode::floor
                          : std::same_as<R, round_nearest> ? rounding_mode::nearest
                                                           : rounding_mode::even;
  const overflow_mode o = std::same_as<O, saturate> ? overflow_mode::saturate
                          : std::same_as<O, wrap>   ? overflow_mode::wrap
                                                    : overflow_mode::checked;
  return {T::integer_bits, T::fraction_bits, r, o};
}

/// A Q format with the constants its arithmetic needs.
class qformat_context {
public:
  explicit qformat_context(const qformat& f)
      : format_(f), name_(f.name()),
        max_raw_(static_cast<std::int64_t>(
            (static_cast<std::uint64_t>(1) << (f.integer_bits + f.fraction_bits)) - 1)),
        min_raw_(-max_raw_ - 1) {}
  [[nodiscard]] const qformat& format() const { return format_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] int fraction_bits() const { return format_.fraction_bits; }
  [[nodiscard]] int integer_bits() const { return format_.integer_bits; }
  [[nodiscard]] int total_bits() const { return format_.total_bits(); }
  [[nodiscard]] std::int64_t max_raw() const { return max_raw_; }
  [[nodiscard]] std::int64_t min_raw() const { return min_raw_; }

private:
  qformat format_;
  std::string name_;
  std::int64_t max_raw_;
  std::int64_t min_raw_;
};

namespace detail {
inline thread_local const qformat_context* active_qformat = nullptr;

inline const qformat_context& qcontext() noexcept {
  const qformat_context* c = active_qformat;
  if (c == nullptr) std::abort(); // a qvalue operation outside any qformat_scope: a bug
  return *c;
}

template <class W>
W round_shift_in(rounding_mode r, W v, int s) noexcept {
  switch (r) {
  case rounding_mode::floor: return round_shift<round_floor>(v, s);
  case rounding_mode::nearest: return round_shift<round_nearest>(v, s);
  case rounding_mode::even: return round_shift<round_nearest_even>(v, s);
  }
  return v;
}

inline int128 round_div_in(rounding_mode r, int128 n, int128 d) noexcept {
  switch (r) {
  case rounding_mode::floor: return round_div<round_floor>(n, d);
  case rounding_mode::nearest: return round_div<round_nearest>(n, d);
  case rounding_mode::even: return round_div<round_nearest_even>(n, d);
  }
  return 0;
}

inline double raw_to_double_in(rounding_mode r, std::int64_t v, int f) noexcept {
  switch (r) {
  case rounding_mode::floor: return raw_to_double<round_floor>(v, f);
  case rounding_mode::nearest: return raw_to_double<round_nearest>(v, f);
  case rounding_mode::even: return raw_to_double<round_nearest_even>(v, f);
  }
  return 0;
}
} // namespace detail

/// Installs a format on this thread for the lifetime of the object (scopes nest).
class qformat_scope {
public:
  explicit qformat_scope(const qformat_context& c) noexcept : previous_(detail::active_qformat) {
    detail::active_qformat = &c;
  }
  ~qformat_scope() { detail::active_qformat = previous_; }
  qformat_scope(const qformat_scope&) = delete;
  qformat_scope& operator=(const qformat_scope&) = delete;

private:
  const qformat_context* previous_;
};

/// A number of the format installed on this thread: raw * 2^-F.
class qvalue {
public:
  constexpr qvalue() noexcept = default;

  /// From an integer, exact when in range; otherwise per the overflow policy.
  template <std::integral Int>
  explicit qvalue(Int x) noexcept {
    const qformat_context& c = detail::qcontext();
    const int I = c.integer_bits();
    const int F = c.fraction_bits();
    if (detail::integer_fits(x, I)) {
      raw_ = static_cast<std::int64_t>(static_cast<int128>(x) * (static_cast<int128>(1) << F));
      return;
    }
    raw_ = out_of_range(c, x < Int{0}, static_cast<std::uint64_t>(x) << F, "from_int",
                        static_cast<double>(x), static_cast<double>(x));
  }
  explicit qvalue(double x) noexcept : raw_(from_floating(x).raw_) {}

  [[nodiscard]] static qvalue from_raw(std::int64_t r) noexcept {
    qvalue q;
    q.raw_ = r;
    return q;
  }
  [[nodiscard]] std::int64_t raw() const noexcept { return raw_; }

  /// A raw value of a format with `from_fraction_bits` fraction bits and rounding
  /// `from_rounding`, converted into this thread's format (what fixed<...>(fixed<I2, F2, ...>)
  /// does).
  [[nodiscard]] static qvalue convert(std::int64_t v, int from_fraction_bits,
                                      rounding_mode from_rounding) noexcept {
    const qformat_context& c = detail::qcontext();
    const int F = c.fraction_bits();
    const double value = detail::raw_to_double_in(from_rounding, v, from_fraction_bits);
    if (F >= from_fraction_bits) {
      const int s = F - from_fraction_bits;
      const std::int64_t hi = c.max_raw() >> s;
      const std::int64_t lo = c.min_raw() >> s;
      if (v >= lo && v <= hi)
        return from_raw(static_cast<std::int64_t>(static_cast<std::uint64_t>(v) << s));
      return from_raw(out_of_range(c, v < 0, static_cast<std::uint64_t>(v) << s, "convert", value,
                                   std::ldexp(static_cast<double>(v), -from_fraction_bits), v));
    }
    const std::int64_t r = detail::round_shift_in(c.format().rounding, v, from_fraction_bits - F);
    return from_raw(finish(c, r, "convert", value, 0.0, v, 0));
  }

  /// To double: exact when the raw value has at most 53 significant bits, otherwise rounded
  /// per the format's rounding.
  explicit operator double() const noexcept {
    const qformat_context& c = detail::qcontext();
    return detail::raw_to_double_in(c.format().rounding, raw_, c.fraction_bits());
  }

  /// Rounds a floating value x (double or a Boost.Multiprecision number) into the format.
  template <class Fl>
  [[nodiscard]] static qvalue from_floating(const Fl& x) noexcept {
    using std::floor;
    using std::fmod;
    using std::isinf;
    using std::isnan;
    using std::ldexp;
    const qformat_context& c = detail::qcontext();
    const qformat& f = c.format();
    if (isnan(x)) {
      counted_events::invalid();
      return qvalue{};
    }
    const double xd = static_cast<double>(x);
    if (isinf(x)) {
      if (f.overflow == overflow_mode::wrap) {
        counted_events::wrap();
        return from_raw(x > 0 ? c.max_raw() : c.min_raw());
      }
      return from_raw(finish(c, x > 0 ? int128{c.max_raw()} + 1 : int128{c.min_raw()} - 1,
                             "from_double", xd, 0.0, 0, 0, true));
    }
    const Fl value_limit = ldexp(Fl(1), 1 + f.integer_bits);
    Fl xr = x;
    bool forced = false;
    if (xr >= value_limit || xr <= -value_limit) {
      forced = true;
      if (f.overflow == overflow_mode::wrap) {
        xr = fmod(xr, value_limit);
      } else {
        xr = xr > 0 ? value_limit : -value_limit;
      }
    }
    const Fl scaled = ldexp(xr, f.fraction_bits);
    const Fl fl = floor(scaled);
    const Fl frac = scaled - fl;
    const Fl hi = floor(ldexp(fl, -32));
    const Fl lo = fl - ldexp(hi, 32);
    int128 v =
        static_cast<int128>(detail::small_integer_to_int64(hi)) * (static_cast<int128>(1) << 32) +
        static_cast<int128>(detail::small_integer_to_int64(lo));
    if (f.rounding == rounding_mode::nearest) {
      if (frac >= Fl(0.5)) ++v;
    } else if (f.rounding == rounding_mode::even) {
      if (frac > Fl(0.5) || (frac == Fl(0.5) && (v & 1) != 0)) ++v;
    }
    return from_raw(finish(c, v, "from_double", xd, 0.0, 0, 0, forced));
  }

  friend qvalue operator+(qvalue a, qvalue b) noexcept {
    return binary(static_cast<int128>(a.raw_) + b.raw_, "+", a, b);
  }
  friend qvalue operator-(qvalue a, qvalue b) noexcept {
    return binary(static_cast<int128>(a.raw_) - b.raw_, "-", a, b);
  }
  friend qvalue operator*(qvalue a, qvalue b) noexcept {
    const qformat_context& c = detail::qcontext();
    const int128 p = static_cast<int128>(a.raw_) * static_cast<int128>(b.raw_);
    return binary(detail::round_shift_in(c.format().rounding, p, c.fraction_bits()), "*", a, b);
  }
  /// Division by zero saturates toward the sign of the dividend (0 / 0 = 0) and is counted.
  friend qvalue operator/(qvalue a, qvalue b) noexcept {
    const qformat_context& c = detail::qcontext();
    if (b.raw_ == 0) {
      counted_events::division_by_zero();
      return from_raw(a.raw_ > 0 ? c.max_raw() : (a.raw_ < 0 ? c.min_raw() : 0));
    }
    const int128 n = static_cast<int128>(a.raw_) * (static_cast<int128>(1) << c.fraction_bits());
    return binary(detail::round_div_in(c.format().rounding, n, b.raw_), "/", a, b);
  }
  qvalue operator-() const noexcept { return binary(-static_cast<int128>(raw_), "neg", *this, {}); }
  qvalue operator+() const noexcept { return *this; }
  qvalue& operator+=(qvalue b) noexcept { return *this = *this + b; }
  qvalue& operator-=(qvalue b) noexcept { return *this = *this - b; }
  qvalue& operator*=(qvalue b) noexcept { return *this = *this * b; }
  qvalue& operator/=(qvalue b) noexcept { return *this = *this / b; }

  friend bool operator==(qvalue a, qvalue b) noexcept { return a.raw_ == b.raw_; }
  friend auto operator<=>(qvalue a, qvalue b) noexcept { return a.raw_ <=> b.raw_; }

  /// The overflow policy applied to an exact raw result v (`forced`: known out of range).
  static std::int64_t finish(const qformat_context& c, int128 v, const char* op, double lhs,
                             double rhs, std::int64_t lhs_raw, std::int64_t rhs_raw,
                             bool forced = false) noexcept {
    if (c.format().overflow == overflow_mode::wrap) {
      const int128 r = detail::wrap_to_bits<int128>(v, c.total_bits());
      if (r != v || forced) counted_events::wrap();
      return static_cast<std::int64_t>(r);
    }
    if (v >= c.min_raw() && v <= c.max_raw() && !forced) return static_cast<std::int64_t>(v);
    if (c.format().overflow == overflow_mode::checked) {
      counted_events::checked_overflow({c.name().c_str(), op, lhs, rhs, lhs_raw, rhs_raw,
                                        detail::wide_to_double(v, c.fraction_bits())});
    } else {
      counted_events::saturation();
    }
    return v > 0 ? c.max_raw() : c.min_raw();
  }

private:
  static qvalue binary(int128 v, const char* op, qvalue a, qvalue b) noexcept {
    const qformat_context& c = detail::qcontext();
    if (c.format().overflow == overflow_mode::checked)
      return from_raw(
          finish(c, v, op, static_cast<double>(a), static_cast<double>(b), a.raw_, b.raw_));
    return from_raw(finish(c, v, op, 0.0, 0.0, 0, 0));
  }

  static std::int64_t out_of_range(const qformat_context& c, bool negative, std::uint64_t modular,
                                   const char* op, double lhs, double exact,
                                   std::int64_t lhs_raw = 0) noexcept {
    switch (c.format().overflow) {
    case overflow_mode::wrap:
      counted_events::wrap();
      return detail::wrap_to_bits<std::int64_t>(static_cast<std::int64_t>(modular), c.total_bits());
    case overflow_mode::checked:
      counted_events::checked_overflow({c.name().c_str(), op, lhs, 0.0, lhs_raw, 0, exact});
      break;
    case overflow_mode::saturate: counted_events::saturation(); break;
    }
    return negative ? c.min_raw() : c.max_raw();
  }

  std::int64_t raw_ = 0;
};

inline qvalue abs(qvalue x) noexcept { return x.raw() < 0 ? -x : x; }
/// sqrt rounded per the format; a negative argument gives 0 and an `invalid` event.
inline qvalue sqrt(qvalue x) noexcept {
  const qformat_context& c = detail::qcontext();
  if (x.raw() < 0) {
    counted_events::invalid();
    return qvalue{};
  }
  const uint128 n = static_cast<uint128>(x.raw()) << c.fraction_bits();
  uint128 r = detail::isqrt(n);
  if (c.format().rounding != rounding_mode::floor && n - r * r > r) ++r;
  return qvalue::from_raw(qvalue::finish(c, static_cast<int128>(r), "sqrt", 0.0, 0.0, 0, 0));
}
inline qvalue min(qvalue a, qvalue b) noexcept { return b < a ? b : a; }
inline qvalue max(qvalue a, qvalue b) noexcept { return a < b ? b : a; }
inline qvalue floor(qvalue x) noexcept {
  const int F = detail::qcontext().fraction_bits();
  return qvalue::from_raw(static_cast<std::int64_t>(static_cast<std::uint64_t>(x.raw() >> F) << F));
}

template <>
struct scalar_traits<qvalue> {
  /// The typed accumulator's width: 64 bits for 16- and 32-bit storage, 128 for 64-bit.
  struct accumulator {
    int128 value = 0;
  };
  static constexpr scalar_kind kind = scalar_kind::fixed_point;
  static constexpr bool counts_events = true; // into the counters of fixed_events.hpp
  /// The width the accumulator models (the typed one's).
  static int accumulator_bits() {
    return detail::qcontext().format().storage_bits() <= 32 ? 64 : 128;
  }
  /// The value with raw integer r, or the highest value where r is beyond it (r >= 0).
  static qvalue from_raw_clamped(std::int64_t r) {
    const std::int64_t top = detail::qcontext().max_raw();
    return qvalue::from_raw(r < top ? r : top);
  }

  static const std::string& name() { return detail::qcontext().name(); }
  static qvalue from_double(double x) { return qvalue(x); }
  static double to_double(qvalue x) { return static_cast<double>(x); }
  template <class Fl>
  static qvalue from_floating(const Fl& x) {
    return qvalue::from_floating(x);
  }
  static std::int64_t to_raw(qvalue x) { return x.raw(); }
  static int fraction_bits() { return detail::qcontext().fraction_bits(); }
  static double resolution() { return std::ldexp(1.0, -fraction_bits()); }
  static double lowest() { return to_double(qvalue::from_raw(detail::qcontext().min_raw())); }
  static double highest() { return to_double(qvalue::from_raw(detail::qcontext().max_raw())); }
  static double default_tolerance() { return std::max(1e-7, resolution()); }

  static accumulator zero_accumulator() { return {}; }
  static void mac(accumulator& acc, qvalue a, qvalue b) {
    const qformat_context& c = detail::qcontext();
    if (c.format().storage_bits() <= 32) {
      const std::int64_t p = a.raw() * b.raw(); // |raw| < 2^31: exact
      std::int64_t sum{};
      if (__builtin_add_overflow(static_cast<std::int64_t>(acc.value), p, &sum)) {
        if (c.format().overflow == overflow_mode::wrap) {
          counted_events::wrap();
        } else {
          counted_events::saturation();
          sum = p > 0 ? INT64_MAX : INT64_MIN;
        }
      }
      acc.value = sum;
      return;
    }
    const int128 p = static_cast<int128>(a.raw()) * b.raw();
    int128 sum{};
    if (__builtin_add_overflow(acc.value, p, &sum)) {
      if (c.format().overflow == overflow_mode::wrap) {
        counted_events::wrap();
      } else {
        counted_events::saturation();
        const int128 max = static_cast<int128>(~static_cast<uint128>(0) >> 1);
        sum = p > 0 ? max : -max - 1;
      }
    }
    acc.value = sum;
  }
  /// -acc, as the typed format's negate: the lowest sum saturates or wraps.
  static accumulator negate(const accumulator& acc) {
    const qformat_context& c = detail::qcontext();
    const bool wraps = c.format().overflow == overflow_mode::wrap;
    accumulator out;
    if (c.format().storage_bits() <= 32) {
      std::int64_t v{};
      if (__builtin_sub_overflow(std::int64_t{0}, static_cast<std::int64_t>(acc.value), &v)) {
        if (wraps) {
          counted_events::wrap();
        } else {
          counted_events::saturation();
          v = INT64_MAX;
        }
      }
      out.value = v;
      return out;
    }
    int128 v{};
    if (__builtin_sub_overflow(int128{0}, acc.value, &v)) {
      if (wraps) {
        counted_events::wrap();
      } else {
        counted_events::saturation();
        v = static_cast<int128>(~static_cast<uint128>(0) >> 1);
      }
    }
    out.value = v;
    return out;
  }
  static qvalue round(const accumulator& acc) {
    const qformat_context& c = detail::qcontext();
    return qvalue::from_raw(
        qvalue::finish(c, detail::round_shift_in(c.format().rounding, acc.value, c.fraction_bits()),
                       "mac", 0.0, 0.0, 0, 0));
  }
  static bool is_finite(qvalue) { return true; }
  /// As the typed format: saturation keeps a product's sign, wrapping can turn it.
  static bool products_keep_sign() {
    return detail::qcontext().format().overflow != overflow_mode::wrap;
  }
  static bool accumulator_wraps() {
    return detail::qcontext().format().overflow == overflow_mode::wrap;
  }
};

} // namespace qmpc

namespace Eigen {
/// Enough for Eigen containers of qvalue (the host's buffers); arithmetic goes through the step.
template <>
struct NumTraits<qmpc::qvalue> : GenericNumTraits<qmpc::qvalue> {
  using Real = qmpc::qvalue;
  using NonInteger = qmpc::qvalue;
  using Literal = qmpc::qvalue;
  using Nested = qmpc::qvalue;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 4,
    MulCost = 8
  };
};
} // namespace Eigen
