#pragma once
// An exact reference for Q-format arithmetic, written independently of numerics/fixed.hpp:
// the exact result as a rational n / d in units of one LSB, rounded by comparing distances to
// the two neighbouring integers, then reduced to the format's range by plain integer rules.
// Int is std::int64_t (fast, for small formats) or boost cpp_int (any width).

#include <qmpc/numerics/fixed_events.hpp>

#include <boost/multiprecision/cpp_int.hpp>

#include <cstdint>
#include <type_traits>

namespace qmpc::test {

using big = boost::multiprecision::number<boost::multiprecision::cpp_int_backend<>,
                                          boost::multiprecision::et_off>;

template <class Int>
Int pow2(int k) {
  Int r = 1;
  for (int i = 0; i < k; ++i) r *= 2;
  return r;
}

template <class Int>
Int floor_div(Int n, Int d) { // d > 0
  Int q = n / d;
  if (q * d > n) q -= 1;
  return q;
}

/// n / d (d > 0) rounded to an integer per rounding policy R.
template <class R, class Int>
Int round_rational(Int n, Int d) {
  const Int lo = floor_div(n, d);
  if constexpr (std::is_same_v<R, round_floor>) {
    return lo;
  } else {
    const Int hi = lo + 1;
    const Int to_lo = n - lo * d; // distances times d
    const Int to_hi = hi * d - n;
    if (to_lo < to_hi) return lo;
    if (to_hi < to_lo) return hi;
    if constexpr (std::is_same_v<R, round_nearest>) {
      return hi; // ties toward +infinity
    } else {
      return (lo % 2 == 0) ? lo : hi; // ties to even
    }
  }
}

template <class Int>
struct expected {
  Int raw;
  bool event; // saturated, wrapped or (checked) overflowed
};

/// Reduces an exact raw value to a format of `bits` total bits per overflow policy O.
template <class O, class Int>
expected<Int> reduce(Int v, int bits) {
  const Int min = -pow2<Int>(bits - 1);
  const Int max = pow2<Int>(bits - 1) - 1;
  if (v >= min && v <= max) return {v, false};
  if constexpr (std::is_same_v<O, wrap>) {
    const Int m = pow2<Int>(bits);
    Int r = (v - min) % m;
    if (r < 0) r += m;
    return {r + min, true};
  } else {
    return {v > max ? max : min, true};
  }
}

/// The event counter the policy increments.
template <class O>
std::uint64_t event_count(const fixed_event_counts& c) {
  if constexpr (std::is_same_v<O, wrap>) {
    return c.wraps;
  } else if constexpr (std::is_same_v<O, checked>) {
    return c.checked_overflows;
  } else {
    return c.saturations;
  }
}

} // namespace qmpc::test
