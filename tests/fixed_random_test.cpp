// Randomised tests of 16-, 32- and 64-bit formats against the exact cpp_int reference,
// including the extremes (lowest, highest, -1 LSB, +-1 LSB, division by tiny values).
// The seed is fixed (QMPC_TEST_SEED overrides it) and printed.

#include "support/exact_fixed.hpp"
#include "support/seed.hpp"

#include <qmpc/numerics/io.hpp>

#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace qmpc::test {
namespace {

template <class T>
class FixedRandom : public ::testing::Test {};

using wide_formats =
    ::testing::Types<counted_fixed<7, 8>, counted_fixed<0, 15, round_floor, wrap>,
                     counted_fixed<15, 16>, counted_fixed<15, 16, round_nearest_even, checked>,
                     counted_fixed<0, 31, round_floor>, counted_fixed<20, 11, round_nearest, wrap>,
                     counted_fixed<31, 32>, counted_fixed<31, 32, round_floor, wrap>,
                     counted_fixed<0, 63, round_nearest_even>,
                     counted_fixed<40, 23, round_nearest, checked>, counted_fixed<63, 0>>;
class format_names {
public:
  template <class T>
  static std::string GetName(int) {
    return test_name(std::string(T::format_name()));
  }
};
TYPED_TEST_SUITE(FixedRandom, wide_formats, format_names);

template <class T>
std::vector<std::int64_t> random_raws(std::mt19937_64& rng, int count) {
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  std::vector<std::int64_t> v = {lo, lo + 1, hi, hi - 1, -1, 0, 1, 2, -2};
  std::uniform_int_distribution<std::int64_t> uniform(lo, hi);
  std::uniform_int_distribution<int> width(0, T::total_bits - 1);
  while (static_cast<int>(v.size()) < count) {
    if (v.size() % 2 == 0) {
      v.push_back(uniform(rng));
    } else { // small magnitudes of every size
      const std::int64_t m = uniform(rng);
      const int w = width(rng);
      v.push_back(w >= 63 ? m : m % (std::int64_t{1} << w));
    }
  }
  return v;
}

TYPED_TEST(FixedRandom, ArithmeticMatchesExactReference) {
  using T = TypeParam;
  using R = typename T::rounding;
  using O = typename T::overflow;
  std::mt19937_64 rng(test_seed(std::string("FixedRandom.") + T::format_name()));
  const auto xs = random_raws<T>(rng, 160);
  const big scale = pow2<big>(T::fraction_bits);
  for (const std::int64_t a : xs) {
    for (const std::int64_t b : xs) {
      const T x = T::from_raw(static_cast<typename T::rep>(a));
      const T y = T::from_raw(static_cast<typename T::rep>(b));
      const big A = a;
      const big B = b;
      const auto check = [&](const char* name, T got, const expected<big>& want,
                             std::uint64_t events) {
        EXPECT_EQ(big(static_cast<std::int64_t>(got.raw())), want.raw)
            << name << " on " << x << " and " << y << " gave " << got;
        EXPECT_EQ(events, want.event ? 1U : 0U) << name << " on " << x << " and " << y;
      };
      auto before = event_count<O>(fixed_events());
      T got = x + y;
      check("+", got, reduce<O>(big(A + B), T::total_bits),
            event_count<O>(fixed_events()) - before);
      before = event_count<O>(fixed_events());
      got = x - y;
      check("-", got, reduce<O>(big(A - B), T::total_bits),
            event_count<O>(fixed_events()) - before);
      before = event_count<O>(fixed_events());
      got = x * y;
      check("*", got, reduce<O>(round_rational<R>(big(A * B), scale), T::total_bits),
            event_count<O>(fixed_events()) - before);
      if (b != 0) {
        before = event_count<O>(fixed_events());
        got = x / y;
        const big n = A * scale;
        check("/", got,
              reduce<O>(b > 0 ? round_rational<R>(n, B) : round_rational<R>(big(-n), big(-B)),
                        T::total_bits),
              event_count<O>(fixed_events()) - before);
      }
    }
  }
}

// To double: exact up to 53 bits, otherwise rounded to 53 bits per the rounding policy.
TYPED_TEST(FixedRandom, ToDoubleRoundsPerPolicy) {
  using T = TypeParam;
  using R = typename T::rounding;
  std::mt19937_64 rng(test_seed(std::string("FixedRandom.ToDouble.") + T::format_name()));
  for (const std::int64_t a : random_raws<T>(rng, 4000)) {
    const big A = a;
    const big mag = A < 0 ? big(-A) : A;
    const int width = mag == 0 ? 0 : static_cast<int>(boost::multiprecision::msb(mag)) + 1;
    const int s = width > 53 ? width - 53 : 0;
    const big m = round_rational<R>(A, pow2<big>(s)); // 53 (or 54 after a carry) bits
    const double want =
        std::ldexp(static_cast<double>(static_cast<std::int64_t>(m)), s - T::fraction_bits);
    EXPECT_EQ(static_cast<double>(T::from_raw(static_cast<typename T::rep>(a))), want) << a;
  }
}

TYPED_TEST(FixedRandom, DivisionByZeroSaturatesAndIsCounted) {
  using T = TypeParam;
  const auto before = fixed_events().divisions_by_zero;
  EXPECT_EQ(T::lsb() / T{}, T::highest());
  EXPECT_EQ(-T::lsb() / T{}, T::lowest());
  EXPECT_EQ(T{} / T{}, T{});
  EXPECT_EQ(fixed_events().divisions_by_zero - before, 3U);
}

TYPED_TEST(FixedRandom, SqrtIsCorrectlyRounded) {
  using T = TypeParam;
  using R = typename T::rounding;
  std::mt19937_64 rng(test_seed(std::string("FixedRandom.Sqrt.") + T::format_name()));
  for (std::int64_t a : random_raws<T>(rng, 2000)) {
    if (a < 0) a = a == static_cast<std::int64_t>(T::min_raw) ? 0 : -a;
    const big n = big(a) * pow2<big>(T::fraction_bits); // sqrt(a 2^F) in LSB units
    const big r = boost::multiprecision::sqrt(n);       // floor
    big want = r;
    if (!std::is_same_v<R, round_floor> && n - r * r > r) want = r + 1;
    EXPECT_EQ(
        big(static_cast<std::int64_t>(sqrt(T::from_raw(static_cast<typename T::rep>(a))).raw())),
        want)
        << a;
  }
}

// The 32 x 32 -> 64 product a Cortex-M0+ computes from four 16 x 16 ones (fixed_arith.hpp,
// mul_by_halves): the 64-bit product on every pair of the values around the halves' and the
// word's edges, and on a million random pairs (the random ones printed by their seed).
static_assert(detail::mul_by_halves(-1, -1) == 1);
static_assert(detail::mul_by_halves(INT32_MIN, INT32_MIN) == std::int64_t{1} << 62);
static_assert(detail::mul_by_halves(INT32_MIN, INT32_MAX) == std::int64_t{INT32_MIN} * INT32_MAX);

TEST(MulByHalves, IsTheExactProduct) {
  std::vector<std::int32_t> edges = {INT32_MIN, INT32_MIN + 1, INT32_MAX - 1, INT32_MAX};
  for (const std::int64_t e : {0LL, 1LL << 15, 1LL << 16, 1LL << 31})
    for (const std::int64_t d : {-2LL, -1LL, 0LL, 1LL, 2LL})
      for (const std::int64_t sign : {-1LL, 1LL}) {
        const std::int64_t v = sign * (e + d);
        if (v >= INT32_MIN && v <= INT32_MAX) edges.push_back(static_cast<std::int32_t>(v));
      }
  int wrong = 0;
  for (const std::int32_t a : edges)
    for (const std::int32_t b : edges)
      if (detail::mul_by_halves(a, b) != std::int64_t{a} * b && ++wrong < 5)
        ADD_FAILURE() << a << " * " << b << ": " << detail::mul_by_halves(a, b);
  std::mt19937_64 rng(test_seed("MulByHalves.IsTheExactProduct"));
  std::uniform_int_distribution<std::int32_t> any(INT32_MIN, INT32_MAX);
  for (int i = 0; i < 1000000; ++i) {
    const std::int32_t a = any(rng) >> (i % 31), b = any(rng) >> (i % 29);
    if (detail::mul_by_halves(a, b) != std::int64_t{a} * b && ++wrong < 5)
      ADD_FAILURE() << a << " * " << b << ": " << detail::mul_by_halves(a, b);
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(edges.size(), 30U);
}

} // namespace
} // namespace qmpc::test
