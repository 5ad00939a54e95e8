// The run-time twin qvalue against the typed fixed<I, F, R, O, counted_events>, operation by
// operation: the same raw result and the same events, for every built-in format (random and
// edge operands, conversions from double, integers, other formats and the reference, and the
// multiply-accumulate), and exhaustively for 16-bit formats (every value through every unary
// operation and every conversion but the one from the reference; every value against 16
// operands for the binary ones; with QMPC_EXHAUSTIVE=1 every pair of q7.8 and q0.15:floor:wrap).

#include "support/seed.hpp"
#include "support/type_list.hpp"

#include <qmpc/numerics/builtin_formats.hpp>
#include <qmpc/numerics/io.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace qmpc::test {
namespace {

/// One operation in both forms: equal raw results and equal events, or a message saying how
/// they differ.
template <class T>
class twin_check {
public:
  twin_check() : context_(format_of<T>()) {}

  /// typed() -> T and twin() -> qvalue (called with the twin's format installed); what() names
  /// the case, on failure only.
  template <class Typed, class Twin, class What>
  bool same(Typed&& typed, Twin&& twin, What&& what) {
    const fixed_event_counts t0 = fixed_events();
    const T a = typed();
    const fixed_event_counts typed_events = fixed_events() - t0;
    std::int64_t b = 0;
    fixed_event_counts twin_events;
    {
      const qformat_scope scope(context_);
      const fixed_event_counts q0 = fixed_events();
      b = twin().raw();
      twin_events = fixed_events() - q0;
    }
    if (static_cast<std::int64_t>(a.raw()) == b && typed_events == twin_events) return true;
    if (++failures_ <= 5)
      ADD_FAILURE() << T::format_name() << ": " << what() << ": typed " << a << " ("
                    << typed_events.total() << " events), twin raw " << b << " ("
                    << twin_events.total() << " events)";
    return false;
  }
  [[nodiscard]] int failures() const { return failures_; }
  [[nodiscard]] const qformat_context& context() const { return context_; }

private:
  qformat_context context_;
  int failures_ = 0;
};

template <class T>
std::string raw_text(std::int64_t a, std::int64_t b) {
  return "raw " + std::to_string(a) + ", " + std::to_string(b);
}

/// The four binary operations on one operand pair.
template <class T>
void binary_ops(twin_check<T>& c, std::int64_t a, std::int64_t b) {
  const T x = T::from_raw(static_cast<typename T::rep>(a));
  const T y = T::from_raw(static_cast<typename T::rep>(b));
  const qvalue qx = qvalue::from_raw(a);
  const qvalue qy = qvalue::from_raw(b);
  c.same([&] { return x + y; }, [&] { return qx + qy; },
         [&] { return std::string("+ on " + raw_text<T>(a, b)); });
  c.same([&] { return x - y; }, [&] { return qx - qy; },
         [&] { return std::string("- on " + raw_text<T>(a, b)); });
  c.same([&] { return x * y; }, [&] { return qx * qy; },
         [&] { return std::string("* on " + raw_text<T>(a, b)); });
  c.same([&] { return x / y; }, [&] { return qx / qy; },
         [&] { return std::string("/ on " + raw_text<T>(a, b)); });
}

/// Negation, abs, sqrt, floor, and the conversion to double.
template <class T>
void unary_ops(twin_check<T>& c, std::int64_t a) {
  const T x = T::from_raw(static_cast<typename T::rep>(a));
  const qvalue q = qvalue::from_raw(a);
  const std::string at = "raw " + std::to_string(a);
  c.same([&] { return -x; }, [&] { return -q; }, [&] { return std::string("negation of " + at); });
  c.same([&] { return abs(x); }, [&] { return abs(q); },
         [&] { return std::string("abs of " + at); });
  c.same([&] { return sqrt(x); }, [&] { return sqrt(q); },
         [&] { return std::string("sqrt of " + at); });
  c.same([&] { return floor(x); }, [&] { return floor(q); },
         [&] { return std::string("floor of " + at); });
  double twin = 0;
  {
    const qformat_scope scope(c.context());
    twin = static_cast<double>(q);
  }
  const double typed = static_cast<double>(x);
  if (std::bit_cast<std::uint64_t>(typed) != std::bit_cast<std::uint64_t>(twin))
    ADD_FAILURE() << T::format_name() << ": to double of " << at << ": " << typed << " vs " << twin;
}

/// Conversions into the format: from doubles near and between its values, from integers, from
/// other formats and from the reference.
template <bool with_reference = true, class T>
void conversions(twin_check<T>& c, std::int64_t a) {
  constexpr int F = T::fraction_bits;
  for (const double offset : {0.0, 0.25, 0.5, 0.75, -0.5}) {
    const double v = std::ldexp(static_cast<double>(a) + offset, -F);
    c.same([&] { return T(v); }, [&] { return qvalue(v); },
           [&] { return std::string("from double " + std::to_string(v)); });
  }
  if constexpr (with_reference) {
    const reference r = ldexp(reference(static_cast<long long>(a)) + reference(1) / 3, -F);
    c.same([&] { return T::from_floating(r); }, [&] { return qvalue::from_floating(r); },
           [&] { return std::string("from the reference near raw " + std::to_string(a)); });
  }
  const auto from = [&](auto other, const char* name) {
    using O = decltype(other);
    const auto o = O::from_raw(static_cast<typename O::rep>(detail::wrap_to_bits<std::int64_t>(
        static_cast<std::int64_t>(static_cast<std::uint64_t>(a) * 977U + 13U), O::total_bits)));
    c.same([&] { return T(o); },
           [&] { return qvalue::convert(o.raw(), O::fraction_bits, format_of<O>().rounding); },
           [&] {
             return std::string(std::string("from ") + name + " raw " + std::to_string(o.raw()));
           });
  };
  from(fixed<3, 12, round_floor>{}, "q3.12:floor");
  from(fixed<15, 16>{}, "q15.16");
  from(fixed<31, 32, round_nearest_even>{}, "q31.32:even");
  from(fixed<0, 63>{}, "q0.63");
  const auto i = static_cast<long long>(a >> F);
  c.same([&] { return T(i); }, [&] { return qvalue(i); },
         [&] { return std::string("from integer " + std::to_string(i)); });
}

template <class T>
std::vector<std::int64_t> edge_raws() {
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  std::vector<std::int64_t> v = {lo, lo + 1, -1, 0, 1, hi - 1, hi};
  if (T::fraction_bits < 63) {
    const std::int64_t one = std::int64_t{1} << T::fraction_bits;
    for (const std::int64_t k : {-one, one, one / 2, -one / 2})
      if (k >= lo && k <= hi) v.push_back(k);
  }
  return v;
}

template <class T>
class TwinBuiltin : public ::testing::Test {};
class twin_names {
public:
  template <class T>
  static std::string GetName(int) {
    return test_name(std::string(T::format_name()));
  }
};
TYPED_TEST_SUITE(TwinBuiltin, counted_builtins, twin_names);

TYPED_TEST(TwinBuiltin, EveryOperationIsBitIdentical) {
  using T = TypeParam;
  twin_check<T> c;
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  std::mt19937_64 rng(test_seed(std::string("TwinBuiltin.") + T::format_name()));
  std::uniform_int_distribution<std::int64_t> any(lo, hi);
  // small raws too: most of the step's values are near zero
  std::uniform_int_distribution<std::int64_t> small(-(std::int64_t{1} << 20),
                                                    std::int64_t{1} << 20);
  std::vector<std::int64_t> raws = edge_raws<T>();
  for (int k = 0; k < 300; ++k) {
    raws.push_back(any(rng));
    const std::int64_t s = small(rng);
    if (s >= lo && s <= hi) raws.push_back(s);
  }
  for (const std::int64_t a : raws) {
    unary_ops(c, a);
    conversions(c, a);
    for (std::size_t j = 0; j < raws.size(); j += 7) binary_ops(c, a, raws[j]);
  }
  // special doubles
  for (const double v :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity(), 1e300, -1e300, 0x1p-1074,
        std::ldexp(1.0, T::integer_bits), -std::ldexp(1.0, T::integer_bits)})
    c.same([&] { return T(v); }, [&] { return qvalue(v); },
           [&] { return std::string("from double " + std::to_string(v)); });
  for (const long long i :
       {std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max(), -1LL, 0LL})
    c.same([&] { return T(i); }, [&] { return qvalue(i); },
           [&] { return std::string("from integer " + std::to_string(i)); });
  const auto u = std::numeric_limits<unsigned long long>::max();
  c.same([&] { return T(u); }, [&] { return qvalue(u); },
         [&] { return std::string("from the largest unsigned integer"); });
  EXPECT_EQ(c.failures(), 0);
}

// Dot products through the multiply-accumulate, some long and large enough to overflow the
// accumulator itself (each product of two near-extreme 32-bit raws is about 2^62).
TYPED_TEST(TwinBuiltin, MultiplyAccumulateIsBitIdentical) {
  using T = TypeParam;
  using tr = scalar_traits<T>;
  using qtr = scalar_traits<qvalue>;
  twin_check<T> c;
  std::mt19937_64 rng(test_seed(std::string("TwinBuiltin.Mac.") + T::format_name()));
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  std::uniform_int_distribution<std::int64_t> any(lo, hi);
  std::uniform_int_distribution<int> length(1, 40);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = length(rng);
    std::vector<std::int64_t> a(static_cast<std::size_t>(n)), b(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      a[i] = trial % 4 == 0 ? hi - (any(rng) & 3) : any(rng) >> (trial % 17);
      b[i] = trial % 4 == 0 ? (trial % 8 == 0 ? hi : lo) : any(rng) >> (trial % 13);
    }
    c.same(
        [&] {
          auto acc = tr::zero_accumulator();
          for (std::size_t i = 0; i < a.size(); ++i)
            tr::mac(acc, T::from_raw(static_cast<typename T::rep>(a[i])),
                    T::from_raw(static_cast<typename T::rep>(b[i])));
          return tr::round(acc);
        },
        [&] {
          auto acc = qtr::zero_accumulator();
          for (std::size_t i = 0; i < a.size(); ++i)
            qtr::mac(acc, qvalue::from_raw(a[i]), qvalue::from_raw(b[i]));
          return qtr::round(acc);
        },
        [&] {
          return std::string("a dot product of " + std::to_string(n) + " terms, trial " +
                             std::to_string(trial));
        });
  }
  EXPECT_EQ(c.failures(), 0);
  // the traits agree on the format's constants
  const qformat_scope scope(c.context());
  EXPECT_EQ(qtr::lowest(), tr::lowest());
  EXPECT_EQ(qtr::highest(), tr::highest());
  EXPECT_EQ(qtr::resolution(), tr::resolution());
  EXPECT_EQ(qtr::default_tolerance(), tr::default_tolerance());
  EXPECT_EQ(qtr::products_keep_sign(), tr::products_keep_sign());
  EXPECT_EQ(std::string(qtr::name()), std::string(tr::name()));
}

// ---- exhaustive over 16-bit formats ----------------------------------------------------------

template <int I, class R, class O>
using q16 = counted_fixed<I, 15 - I, R, O>;

template <class T>
void exhaustive(bool every_pair) {
  twin_check<T> c;
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  std::vector<std::int64_t> partners = edge_raws<T>();
  for (std::int64_t b = lo + 4093; partners.size() < 16; b += 8191) partners.push_back(b);
  for (std::int64_t a = lo; a <= hi && c.failures() == 0; ++a) {
    unary_ops(c, a);
    conversions<false>(c, a); // from the reference: TwinBuiltin covers it
    if (every_pair) {
      for (std::int64_t b = lo; b <= hi; ++b) binary_ops(c, a, b);
    } else {
      for (const std::int64_t b : partners) binary_ops(c, a, b);
    }
  }
  EXPECT_EQ(c.failures(), 0) << T::format_name();
}

template <int... Is>
void every_split(std::integer_sequence<int, Is...>) {
  (exhaustive<q16<Is, round_nearest, saturate>>(false), ...);
}

TEST(TwinExhaustive16, EverySplitOfA16BitWord) {
  every_split(std::make_integer_sequence<int, 16>{});
}

// the other eight policy pairs, on q7.8 (the splits' own edges are covered above)
TEST(TwinExhaustive16, EveryPolicyOnQ7_8) {
  exhaustive<q16<7, round_floor, saturate>>(false);
  exhaustive<q16<7, round_floor, wrap>>(false);
  exhaustive<q16<7, round_floor, checked>>(false);
  exhaustive<q16<7, round_nearest, wrap>>(false);
  exhaustive<q16<7, round_nearest, checked>>(false);
  exhaustive<q16<7, round_nearest_even, saturate>>(false);
  exhaustive<q16<7, round_nearest_even, wrap>>(false);
  exhaustive<q16<7, round_nearest_even, checked>>(false);
}

// Every pair of operands: 2^32 per operation, minutes per format. Run with QMPC_EXHAUSTIVE=1.
TEST(TwinExhaustive16, EveryPairOfOperands) {
  const char* on = std::getenv("QMPC_EXHAUSTIVE");
  if (on == nullptr || std::string(on) != "1")
    GTEST_SKIP() << "every pair of operands: set QMPC_EXHAUSTIVE=1 (minutes per format)";
  std::thread other([] { exhaustive<q16<0, round_floor, wrap>>(true); });
  exhaustive<q16<7, round_nearest, saturate>>(true);
  other.join();
}

} // namespace
} // namespace qmpc::test
