// Typed suites over every scalar type: names, conversions (correctly rounded from the
// reference), resolution and range, the multiply-accumulate, and Eigen integration.

#include "support/scalar_suite.hpp"
#include "support/seed.hpp"

#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/io.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>
#include <qmpc/numerics/scalar_names.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

template <class T>
class ScalarTraits : public ::testing::Test {};

TYPED_TEST_SUITE(ScalarTraits, traits_suite_scalars, scalar_test_names);

template <class T>
using tr = scalar_traits<T>;

TYPED_TEST(ScalarTraits, ModelsTheConcept) { static_assert(scalar<TypeParam>); }

TYPED_TEST(ScalarTraits, NameParsesBackToItself) {
  const std::string n(tr<TypeParam>::name());
  EXPECT_EQ(parse_scalar_name(n).canonical_name(), n);
}

// Every value of a small grid converts to the nearest representable value (ties aside), and
// conversion from the reference agrees with conversion from the (exactly equal) double.
TYPED_TEST(ScalarTraits, ConversionsRoundToNearest) {
  using T = TypeParam;
  const double res = tr<T>::resolution();
  for (int k = -200; k <= 200; ++k) {
    const double x = k * 0.0371 + 0.001;
    const T t = tr<T>::from_double(x);
    const double back = tr<T>::to_double(t);
    const double allowed = tr<T>::kind == scalar_kind::fixed_point ? res : res * std::fabs(x);
    // round to nearest within half a unit; truncation within one unit
    EXPECT_LE(std::fabs(back - x), allowed) << x;
    EXPECT_EQ(tr<T>::to_double(from_reference<T>(reference(x))), back) << x;
    EXPECT_EQ(to_reference(t), reference(back)) << x;
  }
}

// One third from the reference is the correctly rounded value, not a doubly rounded one.
TYPED_TEST(ScalarTraits, FromReferenceIsCorrectlyRounded) {
  using T = TypeParam;
  const reference third = reference(1) / 3;
  const T t = from_reference<T>(third);
  const reference err = abs(to_reference(t) - third);
  const double res = tr<T>::resolution();
  const double bound = tr<T>::kind == scalar_kind::multiprecision ? 0.0 : res; // <= 1 unit
  EXPECT_LE(static_cast<double>(err), bound);
}

// Rounding from the reference takes a double path where that is exact (reference.hpp): the
// result must be the 50-digit path's, bit for bit, with the same events and the same first
// overflow record, on grid points, midpoints and their nearest 50-digit neighbours on either
// side, at every scale up to and past both limits of the double path (half the range,
// |x| 2^F = 2^detail::exact_double_rounding_bits) and out of range, and on zeros and values far
// below one LSB (down to 2^-1200 LSB, below the doubles: their sign must survive the rounding to
// odd).
template <class T>
void expect_rounding_like_the_exact_path(std::mt19937_64& rng, int cases) {
  using t = scalar_traits<T>;
  const int f = t::fraction_bits();
  const double top = std::log2(t::highest()) + 2; // past the range
  std::uniform_real_distribution<double> scale(-f - 3.0, top);
  std::uniform_int_distribution<int> offset_kind(0, 6);
  std::uniform_int_distribution<int> tiny(1, 1200);
  for (int i = 0; i < cases; ++i) {
    // a grid point of the format at a random scale, or one near the double path's limits
    const double mag = i % 7 == 0 ? std::ldexp(1.0, std::min(detail::exact_double_rounding_bits - f,
                                                             static_cast<int>(top) - 3))
                                  : std::exp2(scale(rng));
    const double sign = rng() % 2 ? 1.0 : -1.0;
    reference x = ldexp(reference(std::floor(std::ldexp(mag, f))), -f) * sign;
    const reference lsb = ldexp(reference(1), -f);
    const reference side = rng() % 2 ? lsb : -lsb; // offsets on either side
    switch (offset_kind(rng)) {
    case 0: break;                                         // on the grid
    case 1: x += side / 2; break;                          // a midpoint
    case 2: x += side / 2 + ldexp(lsb, -tiny(rng)); break; // just above it
    case 3: x += side / 2 - ldexp(lsb, -tiny(rng)); break; // just below it
    case 4: x += ldexp(side, -tiny(rng)); break;           // next to a grid point
    case 5: x = i % 11 == 0 ? reference(0) * sign : ldexp(side, -tiny(rng)); break; // near 0
    default: x += side * std::uniform_real_distribution<double>(0, 1)(rng); break;
    }
    reset_fixed_events();
    const T fast = from_reference<T>(x);
    const fixed_event_counts fast_counts = fixed_events();
    const overflow_record fast_record = first_checked_overflow();
    reset_fixed_events();
    const T exact = t::template from_floating<reference>(x);
    const fixed_event_counts exact_counts = fixed_events();
    const overflow_record& exact_record = first_checked_overflow();
    const std::string at = std::string(t::name()) + " at " + x.str(60);
    ASSERT_EQ(t::to_raw(fast), t::to_raw(exact)) << at;
    ASSERT_TRUE(fast_counts == exact_counts) << at;
    ASSERT_EQ(fast_record.present, exact_record.present) << at;
    ASSERT_EQ(fast_record.operation, exact_record.operation) << at;
    ASSERT_EQ(fast_record.lhs, exact_record.lhs) << at;
    ASSERT_EQ(fast_record.exact_result, exact_record.exact_result) << at;
  }
  reset_fixed_events();
}

TEST(ScalarTraits, FixedPointFromTheReferenceRoundsLikeTheExactPath) {
  std::mt19937_64 rng(test_seed("ScalarTraits.FixedPointFromTheReferenceRoundsLikeTheExactPath"));
  expect_rounding_like_the_exact_path<counted_fixed<15, 16>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<15, 16, round_nearest_even, wrap>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<7, 24, round_floor>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<3, 12, round_nearest_even, wrap>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<7, 8, round_nearest, checked>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<31, 32>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<31, 32, round_floor, wrap>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<0, 63, round_nearest_even>>(rng, 4000);
  expect_rounding_like_the_exact_path<counted_fixed<60, 3, round_nearest, wrap>>(rng, 4000);
  // and the run-time formats, which share the rule
  for (const char* name : {"q1.14", "q12.19:floor", "q15.16:even:wrap", "q0.31:floor:checked",
                           "q31.32:even", "q47.16:nearest:wrap", "q0.63"}) {
    const qformat_context context(parse_scalar_name(name).format);
    const qformat_scope scope(context);
    expect_rounding_like_the_exact_path<qvalue>(rng, 2000);
  }
}

TYPED_TEST(ScalarTraits, RangeAndResolutionAreConsistent) {
  using T = TypeParam;
  EXPECT_LT(tr<T>::lowest(), 0.0);
  EXPECT_GT(tr<T>::highest(), 1.0);
  EXPECT_GE(tr<T>::default_tolerance(), 1e-7);
  if constexpr (tr<T>::kind == scalar_kind::fixed_point) {
    EXPECT_EQ(tr<T>::resolution(), std::ldexp(1.0, -T::fraction_bits));
    EXPECT_EQ(tr<T>::highest(), std::ldexp(1.0, T::integer_bits) - tr<T>::resolution());
    EXPECT_GE(tr<T>::default_tolerance(), tr<T>::resolution());
    EXPECT_EQ(Eigen::NumTraits<T>::epsilon(), T::lsb());
    EXPECT_EQ(Eigen::NumTraits<T>::highest(), T::highest());
    EXPECT_EQ(Eigen::NumTraits<T>::lowest(), T::lowest());
  }
}

// The multiply-accumulate of a 36-term dot product against the exact reference: fixed point
// rounds once (within one LSB, half for round-to-nearest), floating types within n eps sum|ab|.
TYPED_TEST(ScalarTraits, DotProductAccuracy) {
  using T = TypeParam;
  constexpr int n = 36;
  Eigen::Matrix<T, n, 1> a;
  Eigen::Matrix<T, n, 1> b;
  reference exact = 0;
  reference sum_abs = 0;
  for (int i = 0; i < n; ++i) {
    a(i) = tr<T>::from_double(std::sin(1.0 + i) * 1.7);
    b(i) = tr<T>::from_double(std::cos(2.0 * i) * 0.9);
    const reference p = to_reference(a(i)) * to_reference(b(i));
    exact += p;
    sum_abs += abs(p);
  }
  const T d = dot(a.data(), b.data(), n);
  const double err = static_cast<double>(abs(to_reference(d) - exact));
  if constexpr (tr<T>::kind == scalar_kind::fixed_point) {
    EXPECT_LE(err, tr<T>::resolution());
  } else {
    EXPECT_LE(err, n * tr<T>::resolution() * static_cast<double>(sum_abs) + 1e-300);
  }
}

// Eigen works on the type: products, reductions, and isApprox with the type's own precision
// (one unit of the type is close, a change of a fifth is not).
TYPED_TEST(ScalarTraits, EigenIntegration) {
  using T = TypeParam;
  Eigen::Matrix<T, 3, 3> m;
  m << tr<T>::from_double(2), tr<T>::from_double(0.5), tr<T>::from_double(0),
      tr<T>::from_double(0.25), tr<T>::from_double(1.5), tr<T>::from_double(0.125),
      tr<T>::from_double(0), tr<T>::from_double(0.5), tr<T>::from_double(1);
  Eigen::Matrix<T, 3, 1> v;
  v << tr<T>::from_double(1), tr<T>::from_double(-1), tr<T>::from_double(0.5);
  const Eigen::Matrix<T, 3, 1> mv = m * v;
  EXPECT_NEAR(tr<T>::to_double(mv(0)), 1.5, 1e-2);
  EXPECT_NEAR(tr<T>::to_double(mv(1)), -1.1875, 1e-2);
  Eigen::Matrix<T, 3, 3> one_unit = m;
  const T unit = tr<T>::from_double(tr<T>::resolution());
  one_unit(0, 0) =
      tr<T>::kind == scalar_kind::fixed_point ? T(m(0, 0) + unit) : T(m(0, 0) * T(T(1) + unit));
  ASSERT_TRUE(m(0, 0) < one_unit(0, 0));
  EXPECT_TRUE(m.isApprox(one_unit));
  Eigen::Matrix<T, 3, 3> far = m;
  far(0, 0) = tr<T>::from_double(3);
  EXPECT_FALSE(m.isApprox(far));
  const Eigen::Matrix<T, 3, 3> mm = m * m.transpose();
  EXPECT_NEAR(tr<T>::to_double(mm(0, 0)), 4.25, 2e-2);
  EXPECT_NEAR(tr<T>::to_double(m.cwiseAbs().maxCoeff()), 2.0, 0.0);
}

TEST(ScalarNames, ParsesEveryFamilyAndPolicy) {
  EXPECT_EQ(parse_scalar_name("f64").canonical_name(), "f64");
  EXPECT_EQ(parse_scalar_name("double").canonical_name(), "f64");
  EXPECT_EQ(parse_scalar_name("Q15.16").canonical_name(), "q15.16");
  EXPECT_EQ(parse_scalar_name("q15.16:nearest:saturate").canonical_name(), "q15.16");
  EXPECT_EQ(parse_scalar_name("q7.24:floor:wrap").canonical_name(), "q7.24:floor:wrap");
  EXPECT_EQ(parse_scalar_name("q0.63:checked").canonical_name(), "q0.63:checked");
  const auto spec = parse_scalar_name("q3.12:even");
  EXPECT_EQ(spec.kind, scalar_spec::family::fixed);
  EXPECT_EQ(spec.format.integer_bits, 3);
  EXPECT_EQ(spec.format.fraction_bits, 12);
  EXPECT_EQ(spec.format.rounding, rounding_mode::even);
  EXPECT_EQ(spec.format.overflow, overflow_mode::saturate);
  EXPECT_EQ(spec.format.storage_bits(), 16);
  EXPECT_EQ(parse_scalar_name("q15.16").format.storage_bits(), 32);
  EXPECT_EQ(parse_scalar_name("q15.17").format.storage_bits(), 64);
}

TEST(ScalarNames, RejectsInvalidNamesWithAReason) {
  const auto message = [](const char* n) {
    try {
      (void)parse_scalar_name(n);
    } catch (const scalar_name_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("q15.50").find("66 bits"), std::string::npos);
  EXPECT_NE(message("f128").find("expected f64"), std::string::npos);
  EXPECT_NE(message("q15").find("qI.F"), std::string::npos);
  EXPECT_NE(message("q15.x").find("non-negative integers"), std::string::npos);
  EXPECT_NE(message("q-1.16").find("non-negative"), std::string::npos);
  EXPECT_NE(message("q15.16:round").find("unknown policy 'round'"), std::string::npos);
  EXPECT_NE(message("q15.16:wrap:floor").find("before the overflow"), std::string::npos);
  EXPECT_NE(message("").find("expected"), std::string::npos);
}

// Every split of a word: q(W-1).0 to q0.(W-1), each parsing back to itself with W bits.
TEST(ScalarNames, WordSplitsCoverEveryFractionLength) {
  for (const int w : {16, 32, 64}) {
    const std::vector<std::string> names = word_splits(w);
    ASSERT_EQ(names.size(), static_cast<std::size_t>(w));
    for (int f = 0; f < w; ++f) {
      const scalar_spec s = parse_scalar_name(names[static_cast<std::size_t>(f)]);
      EXPECT_EQ(s.format.total_bits(), w);
      EXPECT_EQ(s.format.fraction_bits, f);
      EXPECT_EQ(s.format.storage_bits(), w);
      EXPECT_EQ(s.canonical_name(), names[static_cast<std::size_t>(f)]);
    }
  }
  EXPECT_EQ(word_splits(16).front(), "q15.0");
  EXPECT_EQ(word_splits(16).back(), "q0.15");
}

TEST(ScalarTolerance, OneE7IsBelowQ15_16Resolution) {
  using q = fixed<15, 16>;
  // The seed's tolerance rounds to zero in Q15.16: a stop test `d2 < tol` could never pass.
  EXPECT_EQ(scalar_traits<q>::from_double(1e-7), q{});
  EXPECT_GT(scalar_traits<q>::from_double(scalar_traits<q>::default_tolerance()), q{});
}

} // namespace
} // namespace qmpc::test

namespace qmpc::test {
namespace {

// Just above a tie of the narrow type: rounding to double first would land on the tie and
// round to even, the wrong way. from_reference must give the upper neighbour.
template <class T>
void expect_no_double_rounding(int p) {
  const reference x = 1 + ldexp(reference(1), -p) + ldexp(reference(1), -80);
  EXPECT_EQ(scalar_traits<T>::to_double(from_reference<T>(x)), 1.0 + std::ldexp(1.0, 1 - p))
      << scalar_traits<T>::name();
}

TEST(ScalarTraits, NoDoubleRoundingFromReference) {
  expect_no_double_rounding<float>(24);
  expect_no_double_rounding<Eigen::half>(11);
  expect_no_double_rounding<Eigen::bfloat16>(8);
  // and from double to half: 1 + 2^-11 + 2^-40 is a double just above a half tie
  const double above_tie = 1.0 + 0x1p-11 + 0x1p-40;
  EXPECT_EQ(
      scalar_traits<Eigen::half>::to_double(scalar_traits<Eigen::half>::from_double(above_tie)),
      1.0 + 0x1p-10);
  using q = fixed<15, 16>;
  const reference y = ldexp(reference(1), -17) + ldexp(reference(1), -90);
  EXPECT_EQ(from_reference<q>(y), q::lsb());
  using q_floor = fixed<15, 16, round_floor>;
  EXPECT_EQ(from_reference<q_floor>(y).raw(), 0);
}

// The reference's multiply-accumulate works on the backend without a temporary; it must round
// as acc += a * b does (the product to 50 digits, then the sum): random terms over many scales,
// cancellations, an operand that is the accumulator itself, all compared bit for bit.
TEST(ScalarTraits, ReferenceMacRoundsLikeTheExpression) {
  std::mt19937_64 rng(test_seed("ScalarTraits.ReferenceMacRoundsLikeTheExpression"));
  std::uniform_int_distribution<long long> mantissa(-(1LL << 62), 1LL << 62);
  std::uniform_int_distribution<int> scale(-120, 40);
  const auto draw = [&] { // full 50-digit significands, so that products round
    return ldexp(reference(mantissa(rng)) / reference(mantissa(rng) | 1), scale(rng));
  };
  using tr = scalar_traits<reference>;
  reference by_mac = tr::zero_accumulator();
  reference by_expression = 0;
  for (int k = 0; k < 20000; ++k) {
    const reference a = draw();
    const reference b = k % 7 == 0 ? reference(-by_expression / a) : draw(); // cancellations
    tr::mac(by_mac, a, b);
    by_expression += a * b;
    ASSERT_TRUE(by_mac == by_expression) << "term " << k;
    if (k % 1000 == 999) { // the accumulator as an operand
      tr::mac(by_mac, by_mac, b);
      by_expression += by_expression * b;
      ASSERT_TRUE(by_mac == by_expression) << "term " << k << " with acc as an operand";
    }
  }
}

} // namespace
} // namespace qmpc::test
