// The run-time twin qvalue against the typed fixed<I, F, R, O, counted_events>, operation by
// operation: the same raw result and the same events, for every built-in format (random and
// edge operands, conversions from double, integers, other formats and the reference, and the
// multiply-accumulate), and exhaustively for 16-bit formats (every value through every unary
// operation and every conversion but the one from the reference; every value against 16
// operands for the binary ones; with QMPC_EXHAUSTIVE=1 every pair of q7.8 and q0.15:floor:wrap).

#include "support/seed.hpp"
#include "support/type_list.hpp"

#include <qmpc/numerics/builtin_formats.hpp>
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
#include <type_traits>
#include <vector>

namespace qmpc::test {
namespace {

// Each case is an operation on operands, computed by one switch (value_of) for a typed format and
// for the twin; the twin side and the failure text are compiled once (twin_eval, describe): 36
// formats instantiate the switch, not a copy of every call site.
enum class op {
  add,
  sub,
  mul,
  div,
  neg,
  abs,
  sqrt,
  floor,
  from_double,
  from_reference,
  from_q3_12_floor,
  from_q15_16,
  from_q31_32_even,
  from_q0_63,
  from_integer,
  from_unsigned
};

struct operands {
  std::int64_t a = 0, b = 0; ///< raws (of T, or of the source format for a conversion)
  double v = 0;
  long long i = 0;
  unsigned long long u = 0;
  const reference* r = nullptr;
};

struct outcome {
  std::int64_t raw = 0;
  fixed_event_counts events;
  friend bool operator==(const outcome&, const outcome&) = default;
};

/// The source formats of the conversions between formats, by their op.
using q3_12_floor = fixed<3, 12, round_floor>;
using q15_16 = fixed<15, 16>;
using q31_32_even = fixed<31, 32, round_nearest_even>;
using q0_63 = fixed<0, 63>;

/// V(source) for a raw of format O: the typed constructor, or the twin's convert.
template <class V, class O>
V from_format(std::int64_t raw) {
  if constexpr (std::is_same_v<V, qvalue>)
    return qvalue::convert(raw, O::fraction_bits, format_of<O>().rounding);
  else
    return V(O::from_raw(static_cast<typename O::rep>(raw)));
}

/// The operation in V: a typed format, or the twin (in the format installed by the caller).
template <class V>
V value_of(op o, const operands& x) {
  const V a = V::from_raw(static_cast<decltype(V{}.raw())>(x.a));
  const V b = V::from_raw(static_cast<decltype(V{}.raw())>(x.b));
  switch (o) {
  case op::add: return a + b;
  case op::sub: return a - b;
  case op::mul: return a * b;
  case op::div: return a / b;
  case op::neg: return -a;
  case op::abs: return abs(a);
  case op::sqrt: return sqrt(a);
  case op::floor: return floor(a);
  case op::from_double: return V(x.v);
  case op::from_reference: return V::from_floating(*x.r);
  case op::from_q3_12_floor: return from_format<V, q3_12_floor>(x.a);
  case op::from_q15_16: return from_format<V, q15_16>(x.a);
  case op::from_q31_32_even: return from_format<V, q31_32_even>(x.a);
  case op::from_q0_63: return from_format<V, q0_63>(x.a);
  case op::from_integer: return V(x.i);
  case op::from_unsigned: return V(x.u);
  }
  std::abort();
}

template <class T>
outcome typed_eval(op o, const operands& x) {
  const fixed_event_counts before = fixed_events();
  const T result = value_of<T>(o, x);
  return {static_cast<std::int64_t>(result.raw()), fixed_events() - before};
}

/// The twin's result in the context's format.
outcome twin_eval(const qformat_context& context, op o, const operands& x) {
  const qformat_scope scope(context);
  const fixed_event_counts before = fixed_events();
  const std::int64_t raw = value_of<qvalue>(o, x).raw();
  return {raw, fixed_events() - before};
}

std::string describe(op o, const operands& x) {
  const std::string ab = "raw " + std::to_string(x.a) + ", " + std::to_string(x.b);
  const std::string a = "raw " + std::to_string(x.a);
  switch (o) {
  case op::add: return "+ on " + ab;
  case op::sub: return "- on " + ab;
  case op::mul: return "* on " + ab;
  case op::div: return "/ on " + ab;
  case op::neg: return "negation of " + a;
  case op::abs: return "abs of " + a;
  case op::sqrt: return "sqrt of " + a;
  case op::floor: return "floor of " + a;
  case op::from_double: return "from double " + std::to_string(x.v);
  case op::from_reference: return "from the reference near raw " + std::to_string(x.a);
  case op::from_q3_12_floor: return "from q3.12:floor " + a;
  case op::from_q15_16: return "from q15.16 " + a;
  case op::from_q31_32_even: return "from q31.32:even " + a;
  case op::from_q0_63: return "from q0.63 " + a;
  case op::from_integer: return "from integer " + std::to_string(x.i);
  case op::from_unsigned: return "from unsigned integer " + std::to_string(x.u);
  }
  std::abort();
}

class twin_check_base {
public:
  explicit twin_check_base(const qformat& format) : context_(format) {}
  [[nodiscard]] int failures() const { return failures_; }
  [[nodiscard]] const qformat_context& context() const { return context_; }

protected:
  /// Compares the typed result with the twin's; on a difference, says so (the first five).
  bool compare(const char* format, op o, const operands& x, const outcome& typed) {
    const outcome twin = twin_eval(context_, o, x);
    if (typed == twin) return true;
    note_difference(format, describe(o, x), typed, twin);
    return false;
  }
  void note_difference(const char* format, const std::string& what, const outcome& typed,
                       const outcome& twin) {
    if (++failures_ <= 5)
      ADD_FAILURE() << format << ": " << what << ": typed raw " << typed.raw << " ("
                    << typed.events.total() << " events), twin raw " << twin.raw << " ("
                    << twin.events.total() << " events)";
  }

private:
  qformat_context context_;
  int failures_ = 0;
};

template <class T>
class twin_check : public twin_check_base {
public:
  twin_check() : twin_check_base(format_of<T>()) {}
  bool same(op o, const operands& x) {
    return compare(T::format_name(), o, x, typed_eval<T>(o, x));
  }
  /// A result computed by the caller on both sides (the multiply-accumulate).
  bool same(const outcome& typed, const outcome& twin, const std::string& what) {
    if (typed == twin) return true;
    note_difference(T::format_name(), what, typed, twin);
    return false;
  }
};

template <class T>
void binary_ops(twin_check<T>& c, std::int64_t a, std::int64_t b) {
  const operands x{a, b};
  for (const op o : {op::add, op::sub, op::mul, op::div}) c.same(o, x);
}

template <class T>
void unary_ops(twin_check<T>& c, std::int64_t a) {
  const operands x{a};
  for (const op o : {op::neg, op::abs, op::sqrt, op::floor}) c.same(o, x);
  const qvalue q = qvalue::from_raw(a);
  double twin = 0;
  {
    const qformat_scope scope(c.context());
    twin = static_cast<double>(q);
  }
  const double typed = static_cast<double>(T::from_raw(static_cast<typename T::rep>(a)));
  if (std::bit_cast<std::uint64_t>(typed) != std::bit_cast<std::uint64_t>(twin))
    ADD_FAILURE() << T::format_name() << ": to double of raw " << a << ": " << typed << " vs "
                  << twin;
}

/// The raw of another format that a conversion starts from, spread from a.
std::int64_t other_raw(std::int64_t a, int total_bits) {
  return detail::wrap_to_bits<std::int64_t>(
      static_cast<std::int64_t>(static_cast<std::uint64_t>(a) * 977U + 13U), total_bits);
}

template <bool with_reference = true, class T>
void conversions(twin_check<T>& c, std::int64_t a) {
  constexpr int F = T::fraction_bits;
  for (const double offset : {0.0, 0.25, 0.5, 0.75, -0.5}) {
    operands x;
    x.v = std::ldexp(static_cast<double>(a) + offset, -F);
    c.same(op::from_double, x);
  }
  if constexpr (with_reference) {
    const reference r = ldexp(reference(static_cast<long long>(a)) + reference(1) / 3, -F);
    operands x;
    x.a = a;
    x.r = &r;
    c.same(op::from_reference, x);
  }
  c.same(op::from_q3_12_floor, {other_raw(a, q3_12_floor::total_bits)});
  c.same(op::from_q15_16, {other_raw(a, q15_16::total_bits)});
  c.same(op::from_q31_32_even, {other_raw(a, q31_32_even::total_bits)});
  c.same(op::from_q0_63, {other_raw(a, q0_63::total_bits)});
  operands x;
  x.i = static_cast<long long>(a >> F);
  c.same(op::from_integer, x);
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
        std::ldexp(1.0, T::integer_bits), -std::ldexp(1.0, T::integer_bits)}) {
    operands x;
    x.v = v;
    c.same(op::from_double, x);
  }
  for (const long long i :
       {std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max(), -1LL, 0LL}) {
    operands x;
    x.i = i;
    c.same(op::from_integer, x);
  }
  operands x;
  x.u = std::numeric_limits<unsigned long long>::max();
  c.same(op::from_unsigned, x);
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
    const fixed_event_counts t0 = fixed_events();
    auto acc = tr::zero_accumulator();
    for (std::size_t i = 0; i < a.size(); ++i)
      tr::mac(acc, T::from_raw(static_cast<typename T::rep>(a[i])),
              T::from_raw(static_cast<typename T::rep>(b[i])));
    const outcome typed{static_cast<std::int64_t>(tr::round(acc).raw()), fixed_events() - t0};
    // and its negative, rounded (two-sided rows' opposite row): the lowest sum, which a saturated
    // or wrapped accumulator may hold, has none
    const fixed_event_counts t1 = fixed_events();
    const outcome typed_negative{static_cast<std::int64_t>(tr::round(tr::negate(acc)).raw()),
                                 fixed_events() - t1};
    outcome twin, twin_negative;
    {
      const qformat_scope scope(c.context());
      const fixed_event_counts q0 = fixed_events();
      auto qacc = qtr::zero_accumulator();
      for (std::size_t i = 0; i < a.size(); ++i)
        qtr::mac(qacc, qvalue::from_raw(a[i]), qvalue::from_raw(b[i]));
      twin = {qtr::round(qacc).raw(), fixed_events() - q0};
      const fixed_event_counts q1 = fixed_events();
      twin_negative = {qtr::round(qtr::negate(qacc)).raw(), fixed_events() - q1};
    }
    const std::string what =
        "a dot product of " + std::to_string(n) + " terms, trial " + std::to_string(trial);
    c.same(typed, twin, what);
    c.same(typed_negative, twin_negative, "the negative of " + what);
  }
  EXPECT_EQ(c.failures(), 0);
  // by hand: the lowest sum has no opposite; it saturates to the highest (one saturation), or
  // wraps to itself (one wrap), and any other sum's negative is exact
  typename tr::accumulator low, one;
  low.value = std::numeric_limits<decltype(low.value)>::min();
  one.value = 1;
  const fixed_event_counts e0 = fixed_events();
  const auto negative_low = tr::negate(low);
  const fixed_event_counts e = fixed_events() - e0;
  if (tr::accumulator_wraps()) {
    EXPECT_EQ(negative_low.value, low.value);
    EXPECT_EQ(e.wraps, 1U);
  } else {
    EXPECT_EQ(negative_low.value, std::numeric_limits<decltype(low.value)>::max());
    EXPECT_EQ(e.saturations, 1U);
  }
  EXPECT_EQ(e.total(), 1U);
  EXPECT_EQ(tr::negate(one).value, -1);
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
