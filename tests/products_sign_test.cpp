// products_keep_sign() (numerics/traits.hpp) against what the arithmetic does, in every scalar
// type of the traits' suite and in the policies that suite leaves out. Its own source in the
// fixed-point arithmetic's program: every w of a 16-bit format against 72 values of v is work
// that the arithmetic compiled here does, so it is optimised with that program (HEAVY).

#include "support/scalar_suite.hpp"
#include "support/seed.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

template <class T>
using tr = scalar_traits<T>;

template <class T>
class ProductsKeepSign : public ::testing::Test {};

TYPED_TEST_SUITE(ProductsKeepSign, traits_suite_scalars, scalar_test_names);

// products_keep_sign() is what lets the step set lambda_i = 0 where w_i >= 0 without forming
// -(w_i / T_ii) (core/hildreth_step.hpp): max(0, -(w v)) is 0 for every w >= 0 and v >= 0 tried
// (every w of a 16-bit format against edge and random v; edges, specials and random values
// otherwise), in every type that states it and in floating point (which does not, for speed);
// a wrapping format must not state it, and with an integer bit some such pair gives a positive
// candidate (with none, q0.F, products of values in [0, 1) cannot wrap: the trait is merely
// conservative there).
template <class T>
void check_products_keep_sign() {
  const T zero(0);
  std::mt19937_64 rng(
      test_seed(std::string("ScalarTraits.ProductsKeepSign.") + std::string(tr<T>::name())));
  std::vector<T> w, v; // values >= 0 (or unordered)
  if constexpr (tr<T>::kind == scalar_kind::fixed_point) {
    const std::int64_t top = tr<T>::to_raw(T::highest());
    const std::int64_t one = std::int64_t{1} << tr<T>::fraction_bits();
    std::uniform_int_distribution<std::int64_t> any(0, top);
    for (const std::int64_t r :
         {std::int64_t{0}, std::int64_t{1}, top, top - 1, one, one / 2, top / 2, top / 2 + 1})
      if (r >= 0 && r <= top) v.push_back(T::from_raw(static_cast<typename T::rep>(r)));
    for (int k = 0; k < 64; ++k) v.push_back(T::from_raw(static_cast<typename T::rep>(any(rng))));
    if (top < (std::int64_t{1} << 16)) {
      for (std::int64_t r = 0; r <= top; ++r)
        w.push_back(T::from_raw(static_cast<typename T::rep>(r)));
    } else {
      w = v;
      for (int k = 0; k < 4096; ++k)
        w.push_back(T::from_raw(static_cast<typename T::rep>(any(rng) >> (k % 40))));
    }
  } else {
    const double big = tr<T>::highest();
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (const double d :
         {0.0, -0.0, 1.0, 0.5, 1e-30, 1e-300, big, big / 3,
          std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::quiet_NaN()})
      v.push_back(tr<T>::from_double(d));
    v.push_back(std::numeric_limits<T>::denorm_min());
    for (int k = 0; k < 64; ++k)
      v.push_back(tr<T>::from_double(std::ldexp(unit(rng), static_cast<int>(rng() % 200) - 100)));
    w = v;
    for (int k = 0; k < 2048; ++k)
      w.push_back(tr<T>::from_double(std::ldexp(unit(rng), static_cast<int>(rng() % 400) - 200)));
  }
  long positive = 0;
  for (const T& a : w)
    for (const T& b : v) {
      ASSERT_FALSE(a < zero);
      ASSERT_FALSE(b < zero);
      const T candidate = -(a * b);
      if (zero < candidate) ++positive;
    }
  if constexpr (tr<T>::kind == scalar_kind::fixed_point) {
    constexpr bool wraps = std::same_as<typename T::overflow, wrap>;
    EXPECT_EQ(products_keep_sign<T>(), !wraps) << tr<T>::name();
    if (wraps && T::integer_bits > 0) {
      EXPECT_GT(positive, 0) << "no pair shows why the step must multiply in " << tr<T>::name();
    } else {
      EXPECT_EQ(positive, 0) << "a product of two values >= 0 came out negative in "
                             << tr<T>::name();
    }
  } else {
    EXPECT_FALSE(products_keep_sign<T>()); // floating point keeps the seed's expression
    EXPECT_EQ(positive, 0) << "a product of two values >= 0 came out negative";
  }
}

TYPED_TEST(ProductsKeepSign, AsStated) { check_products_keep_sign<TypeParam>(); }

// the rounding and overflow policies, and the 64-bit storage, that the list above leaves out
TEST(ProductsKeepSign, InEveryPolicy) {
  check_products_keep_sign<fixed<7, 8, round_floor>>();
  check_products_keep_sign<fixed<7, 8, round_nearest_even>>();
  check_products_keep_sign<fixed<7, 8, round_floor, wrap>>();
  check_products_keep_sign<fixed<0, 15, round_floor, wrap>>();
  check_products_keep_sign<fixed<15, 48, round_floor>>();
  check_products_keep_sign<fixed<15, 48, round_nearest_even>>();
  check_products_keep_sign<fixed<15, 48, round_nearest, wrap>>();
}

} // namespace
} // namespace qmpc::test
