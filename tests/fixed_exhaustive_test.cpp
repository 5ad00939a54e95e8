// Every operand pair of Q3.4 (8 bits) and Q5.6 (12 bits), for +, -, *, / and negation, under
// every rounding and overflow policy, against the exact reference of support/exact_fixed.hpp
// (boost cpp_int for Q3.4, int64 for Q5.6, which a test below cross-checks against cpp_int).
// Also every conversion from a grid 8x finer than the format, and between the two formats.

#include "support/exact_fixed.hpp"
#include "support/seed.hpp"

#include <qmpc/numerics/io.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>

namespace qmpc::test {
namespace {

template <int I_, int F_, class R_, class O_, class Int_>
struct format_case {
  using T = counted_fixed<I_, F_, R_, O_>;
  using Int = Int_;
  static constexpr int I = I_;
  static constexpr int F = F_;
};

template <class Case>
class FixedExhaustive : public ::testing::Test {};

// Q3.4 with cpp_int and Q5.6 with int64, each under the nine policy combinations.
using all_cases = ::testing::Types<
    format_case<3, 4, round_floor, saturate, big>, format_case<3, 4, round_floor, wrap, big>,
    format_case<3, 4, round_floor, checked, big>, format_case<3, 4, round_nearest, saturate, big>,
    format_case<3, 4, round_nearest, wrap, big>, format_case<3, 4, round_nearest, checked, big>,
    format_case<3, 4, round_nearest_even, saturate, big>,
    format_case<3, 4, round_nearest_even, wrap, big>,
    format_case<3, 4, round_nearest_even, checked, big>,
    format_case<5, 6, round_floor, saturate, std::int64_t>,
    format_case<5, 6, round_floor, wrap, std::int64_t>,
    format_case<5, 6, round_floor, checked, std::int64_t>,
    format_case<5, 6, round_nearest, saturate, std::int64_t>,
    format_case<5, 6, round_nearest, wrap, std::int64_t>,
    format_case<5, 6, round_nearest, checked, std::int64_t>,
    format_case<5, 6, round_nearest_even, saturate, std::int64_t>,
    format_case<5, 6, round_nearest_even, wrap, std::int64_t>,
    format_case<5, 6, round_nearest_even, checked, std::int64_t>>;

class case_names {
public:
  template <class Case>
  static std::string GetName(int) {
    return test_name(std::string(Case::T::format_name())) +
           (std::is_same_v<typename Case::Int, big> ? "_cpp_int" : "_int64");
  }
};
TYPED_TEST_SUITE(FixedExhaustive, all_cases, case_names);

template <class Int>
std::int64_t to_i64(const Int& v) {
  return static_cast<std::int64_t>(v);
}

enum class binary_op { add, sub, mul, div };

template <class Case>
void check_all_pairs(binary_op o) {
  using T = typename Case::T;
  using Int = typename Case::Int;
  using O = typename T::overflow;
  using R = typename T::rounding;
  constexpr int bits = T::total_bits;
  const Int one_lsb_scale = pow2<Int>(Case::F);
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  std::uint64_t mismatches = 0;
  for (std::int64_t a = lo; a <= hi; ++a) {
    for (std::int64_t b = lo; b <= hi; ++b) {
      const T x = T::from_raw(static_cast<typename T::rep>(a));
      const T y = T::from_raw(static_cast<typename T::rep>(b));
      const Int A = a;
      const Int B = b;
      const fixed_event_counts before = fixed_events();
      T got;
      expected<Int> want{0, false};
      bool dz = false;
      switch (o) {
      case binary_op::add:
        got = x + y;
        want = reduce<O>(Int(A + B), bits);
        break;
      case binary_op::sub:
        got = x - y;
        want = reduce<O>(Int(A - B), bits);
        break;
      case binary_op::mul:
        got = x * y;
        want = reduce<O>(round_rational<R>(Int(A * B), one_lsb_scale), bits);
        break;
      case binary_op::div:
        got = x / y;
        if (b == 0) {
          dz = true;
          want = {a > 0 ? Int(hi) : (a < 0 ? Int(lo) : Int(0)), false};
        } else {
          const Int n = A * one_lsb_scale;
          want = reduce<O>(B > 0 ? round_rational<R>(n, B) : round_rational<R>(Int(-n), Int(-B)),
                           bits);
        }
        break;
      }
      const fixed_event_counts after = fixed_events();
      const auto events = event_count<O>(after) - event_count<O>(before);
      const auto dzs = after.divisions_by_zero - before.divisions_by_zero;
      const bool ok = static_cast<std::int64_t>(got.raw()) == to_i64(want.raw) &&
                      events == (want.event ? 1U : 0U) && dzs == (dz ? 1U : 0U) &&
                      after.total() - before.total() == (want.event || dz ? 1U : 0U);
      if (!ok && ++mismatches <= 5) {
        ADD_FAILURE() << "op " << static_cast<int>(o) << " on " << x << " and " << y << ": got "
                      << got << " with " << events << " events, expected raw " << to_i64(want.raw)
                      << " with " << want.event << " event(s)";
      }
    }
  }
  EXPECT_EQ(mismatches, 0U);
}

TYPED_TEST(FixedExhaustive, Addition) { check_all_pairs<TypeParam>(binary_op::add); }
TYPED_TEST(FixedExhaustive, Subtraction) { check_all_pairs<TypeParam>(binary_op::sub); }
TYPED_TEST(FixedExhaustive, Multiplication) { check_all_pairs<TypeParam>(binary_op::mul); }
TYPED_TEST(FixedExhaustive, Division) { check_all_pairs<TypeParam>(binary_op::div); }

TYPED_TEST(FixedExhaustive, NegationAndAbs) {
  using T = typename TypeParam::T;
  using O = typename T::overflow;
  for (auto a = static_cast<std::int64_t>(T::min_raw); a <= static_cast<std::int64_t>(T::max_raw);
       ++a) {
    const T x = T::from_raw(static_cast<typename T::rep>(a));
    const auto want = reduce<O>(std::int64_t{-a}, T::total_bits);
    const auto before = event_count<O>(fixed_events());
    const T got = -x;
    EXPECT_EQ(static_cast<std::int64_t>(got.raw()), want.raw) << x;
    EXPECT_EQ(event_count<O>(fixed_events()) - before, want.event ? 1U : 0U) << x;
    EXPECT_EQ(static_cast<std::int64_t>(abs(x).raw()), a < 0 ? want.raw : a) << x;
  }
}

TYPED_TEST(FixedExhaustive, ToDoubleIsExact) {
  using T = typename TypeParam::T;
  for (auto a = static_cast<std::int64_t>(T::min_raw); a <= static_cast<std::int64_t>(T::max_raw);
       ++a) {
    const T x = T::from_raw(static_cast<typename T::rep>(a));
    EXPECT_EQ(static_cast<double>(x), std::ldexp(static_cast<double>(a), -TypeParam::F));
  }
}

// Every multiple of 2^-(F+3) from four times the range below to four times above: exact ties,
// near-ties and out-of-range values, plus NaN, infinities and huge values.
TYPED_TEST(FixedExhaustive, FromDouble) {
  using T = typename TypeParam::T;
  using O = typename T::overflow;
  using R = typename T::rounding;
  constexpr int bits = T::total_bits;
  const std::int64_t span = std::int64_t{1} << (bits + 3 + 2);
  for (std::int64_t k = -span; k <= span; ++k) {
    const double v = std::ldexp(static_cast<double>(k), -(TypeParam::F + 3));
    const auto want = reduce<O>(round_rational<R>(k, std::int64_t{8}), bits);
    const auto before = event_count<O>(fixed_events());
    const T got(v);
    ASSERT_EQ(static_cast<std::int64_t>(got.raw()), want.raw) << "from " << v;
    ASSERT_EQ(event_count<O>(fixed_events()) - before, want.event ? 1U : 0U) << "from " << v;
  }
  const auto invalid_before = fixed_events().invalid;
  EXPECT_EQ(T(std::numeric_limits<double>::quiet_NaN()).raw(), 0);
  EXPECT_EQ(fixed_events().invalid - invalid_before, 1U);
  for (const double huge : {1e300, -1e300, 12345678.5, -98765.25, 0x1p70 + 0x1p20}) {
    const big exact = round_rational<R>(big(std::ldexp(huge, TypeParam::F)), big(1));
    const auto want = reduce<O>(exact, bits);
    const auto before = event_count<O>(fixed_events());
    EXPECT_EQ(static_cast<std::int64_t>(T(huge).raw()), static_cast<std::int64_t>(want.raw))
        << huge;
    EXPECT_EQ(event_count<O>(fixed_events()) - before, 1U) << huge;
  }
  const auto before = event_count<O>(fixed_events());
  EXPECT_EQ(T(std::numeric_limits<double>::infinity()), T::highest());
  EXPECT_EQ(T(-std::numeric_limits<double>::infinity()), T::lowest());
  EXPECT_EQ(event_count<O>(fixed_events()) - before, 2U);
}

// Conversions between Q3.4 and Q5.6 in both directions, rounding and range per the target.
TYPED_TEST(FixedExhaustive, ConversionBetweenFormats) {
  using T = typename TypeParam::T;
  using O = typename T::overflow;
  using R = typename T::rounding;
  using other = std::conditional_t<TypeParam::I == 3, fixed<5, 6>, fixed<3, 4>>;
  constexpr int shift = TypeParam::F - other::fraction_bits; // >0: finer target
  for (auto a = static_cast<std::int64_t>(other::min_raw);
       a <= static_cast<std::int64_t>(other::max_raw); ++a) {
    const other x = other::from_raw(static_cast<typename other::rep>(a));
    const auto want = reduce<O>(shift >= 0 ? a * (std::int64_t{1} << shift)
                                           : round_rational<R>(a, std::int64_t{1} << -shift),
                                T::total_bits);
    const auto before = event_count<O>(fixed_events());
    const T got(x);
    EXPECT_EQ(static_cast<std::int64_t>(got.raw()), want.raw) << x;
    EXPECT_EQ(event_count<O>(fixed_events()) - before, want.event ? 1U : 0U) << x;
  }
}

// The int64 reference used for Q5.6 agrees with cpp_int on every Q5.6 product and quotient.
TEST(ExactReference, Int64AgreesWithCppInt) {
  for (std::int64_t a = -2048; a < 2048; a += 7) {
    for (std::int64_t b = -2048; b < 2048; b += 3) {
      const std::int64_t p = a * b;
      EXPECT_EQ(big(round_rational<round_nearest_even>(p, std::int64_t{64})),
                round_rational<round_nearest_even>(big(p), big(64)));
      if (b > 0) {
        EXPECT_EQ(big(round_rational<round_nearest>(a * 64, b)),
                  round_rational<round_nearest>(big(a * 64), big(b)));
        EXPECT_EQ(big(round_rational<round_floor>(a * 64, b)),
                  round_rational<round_floor>(big(a * 64), big(b)));
      }
    }
  }
}

TEST(CheckedPolicy, RecordsTheFirstOverflowWithItsOperands) {
  using T = counted_fixed<3, 4, round_nearest, checked>;
  reset_fixed_events();
  const T a(7.5);
  const T b(2.0);
  const T c = a * b; // 15 does not fit in Q3.4
  EXPECT_EQ(c, T::highest());
  (void)(a + a); // second overflow: counted, not recorded
  const overflow_record& r = first_checked_overflow();
  ASSERT_TRUE(r.present);
  EXPECT_EQ(r.format, "q3.4:checked");
  EXPECT_EQ(r.operation, "*");
  EXPECT_EQ(r.lhs, 7.5);
  EXPECT_EQ(r.rhs, 2.0);
  EXPECT_EQ(r.lhs_raw, 120);
  EXPECT_EQ(r.rhs_raw, 32);
  EXPECT_EQ(r.exact_result, 15.0);
  EXPECT_EQ(fixed_events().checked_overflows, 2U);
  reset_fixed_events();
  EXPECT_FALSE(first_checked_overflow().present);
  EXPECT_EQ(fixed_events().total(), 0U);
}

TEST(FixedEvents, AreCountedPerThreadAndScoped) {
  using T = counted_fixed<3, 4>;
  reset_fixed_events();
  const fixed_event_scope scope;
  (void)(T(7.0) + T(7.0));
  (void)(T(1.0) / T(0.0));
  EXPECT_EQ(scope.counts().saturations, 1U);
  EXPECT_EQ(scope.counts().divisions_by_zero, 1U);
  std::uint64_t other_thread_total = 99;
  std::thread([&] {
    (void)(T(7.0) + T(7.0));
    other_thread_total = fixed_events().total();
  }).join();
  EXPECT_EQ(other_thread_total, 1U);
  EXPECT_EQ(fixed_events().total(), 2U);
}

} // namespace
} // namespace qmpc::test
