// RapidCheck properties of fixed point: round trip, monotone rounding, saturation stays in
// range, every event counted exactly once. RapidCheck prints the seed of every run and the
// shrunk counterexample (value and raw bits) of a failure; ctest fixes seed and case count.

#include "support/exact_fixed.hpp"

#include <qmpc/numerics/io.hpp>
#include <qmpc/numerics/reference.hpp>

#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>

namespace qmpc::test {
namespace {

template <class T>
rc::Gen<T> any_fixed() {
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  return rc::gen::map(rc::gen::oneOf(rc::gen::inRange<std::int64_t>(lo, hi), rc::gen::just(hi)),
                      [](std::int64_t r) { return T::from_raw(static_cast<typename T::rep>(r)); });
}

template <class T>
void round_trip() {
  const T x = *any_fixed<T>();
  // exact through the reference; through double only while 1 + I + F <= 53 bits, beyond that
  // within the 2^(bits - 53) LSB that double's 53-bit significand can hold
  RC_ASSERT(from_reference<T>(to_reference(x)) == x);
  const T back(static_cast<double>(x));
  const std::int64_t allowed = T::total_bits <= 53 ? 0 : std::int64_t{1} << (T::total_bits - 53);
  const auto diff = static_cast<double>(back.raw()) - static_cast<double>(x.raw());
  RC_ASSERT(std::fabs(diff) <= static_cast<double>(allowed));
}
RC_GTEST_PROP(FixedProperties, RoundTripQ15_16, ()) { round_trip<fixed<15, 16>>(); }
RC_GTEST_PROP(FixedProperties, RoundTripQ3_12Floor, ()) { round_trip<fixed<3, 12, round_floor>>(); }
RC_GTEST_PROP(FixedProperties, RoundTripQ31_32, ()) { round_trip<fixed<31, 32>>(); }
RC_GTEST_PROP(FixedProperties, RoundTripQ10_53, ()) { round_trip<fixed<10, 53>>(); }

template <class T>
void monotone_rounding() {
  const double a = *rc::gen::inRange(-100000, 100000) / 977.0;
  const double b = *rc::gen::inRange(-100000, 100000) / 977.0;
  const double lo = std::fmin(a, b);
  const double hi = std::fmax(a, b);
  RC_ASSERT(T(lo) <= T(hi));
  // multiplication by a non-negative value is monotone too
  const T c = T(std::fabs(a) / 64.0);
  RC_ASSERT(T(lo) * c <= T(hi) * c);
}
RC_GTEST_PROP(FixedProperties, MonotoneQ7_24Floor, ()) {
  monotone_rounding<fixed<7, 24, round_floor>>();
}
RC_GTEST_PROP(FixedProperties, MonotoneQ7_8Nearest, ()) { monotone_rounding<fixed<7, 8>>(); }
RC_GTEST_PROP(FixedProperties, MonotoneQ15_16Even, ()) {
  monotone_rounding<fixed<15, 16, round_nearest_even>>();
}

// A saturating result is always in range, and equals the clamped exact result.
template <class T>
void saturation_in_range() {
  const T x = *any_fixed<T>();
  const T y = *any_fixed<T>();
  const double exact_sum = static_cast<double>(x) + static_cast<double>(y);
  const T s = x + y;
  RC_ASSERT(s >= T::lowest());
  RC_ASSERT(s <= T::highest());
  const double clamped = std::fmin(std::fmax(exact_sum, static_cast<double>(T::lowest())),
                                   static_cast<double>(T::highest()));
  RC_ASSERT(static_cast<double>(s) == clamped);
}
RC_GTEST_PROP(FixedProperties, SaturationInRangeQ3_4, ()) { saturation_in_range<fixed<3, 4>>(); }
RC_GTEST_PROP(FixedProperties, SaturationInRangeQ15_16, ()) {
  saturation_in_range<fixed<15, 16>>();
}

// Each operation that leaves the range is counted exactly once, and nothing else is.
template <class T>
void events_counted_once() {
  using R = typename T::rounding;
  using O = typename T::overflow;
  const T x = *any_fixed<T>();
  const T y = *any_fixed<T>();
  const std::int64_t a = x.raw();
  const std::int64_t b = y.raw();
  const fixed_event_scope scope;
  (void)(x + y);
  (void)(x - y);
  (void)(x * y);
  const auto out = [](std::int64_t v) { return reduce<O>(v, T::total_bits).event ? 1U : 0U; };
  const std::uint64_t expected =
      out(a + b) + out(a - b) + out(round_rational<R>(a * b, std::int64_t{1} << T::fraction_bits));
  RC_ASSERT(scope.counts().total() == expected);
  RC_ASSERT(event_count<O>(scope.counts()) == expected);
}
RC_GTEST_PROP(FixedProperties, EventsCountedOnceQ3_4Wrap, ()) {
  events_counted_once<counted_fixed<3, 4, round_floor, wrap>>();
}
RC_GTEST_PROP(FixedProperties, EventsCountedOnceQ7_8, ()) {
  events_counted_once<counted_fixed<7, 8>>();
}

} // namespace
} // namespace qmpc::test
