// Fuzz harness 1: fixed-point arithmetic against the exact reference (cpp_int), for fuzzed
// formats, policies, operations and operands, including conversions from any double (NaN,
// infinities, subnormals), and the run-time twin qvalue against the typed format on the same
// operands (same bits, same events). Any mismatch or miscounted event aborts.
//
// Input: [format selector][operation][8 bytes a][8 bytes b]...

#include "support/exact_fixed.hpp"

#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

using namespace qmpc;
using qmpc::test::big;

[[noreturn]] void fail(const char* what, const std::string& format, std::int64_t a,
                       std::int64_t b) {
  std::fprintf(stderr, "fuzz_fixed: %s mismatch in %s on raw %lld and %lld\n", what, format.c_str(),
               static_cast<long long>(a), static_cast<long long>(b));
  std::abort();
}

/// The exact rational value of a finite double, as n / 2^k.
void exact_double(double x, big& n, int& k) {
  int e = 0;
  const double m = std::frexp(x, &e); // x = m 2^e, 0.5 <= |m| < 1
  n = big(static_cast<long long>(std::ldexp(m, 53)));
  k = 53 - e;
  if (k < 0) {
    n <<= static_cast<unsigned>(-k);
    k = 0;
  }
}

template <class T>
void check_format(const std::uint8_t* data, std::size_t size) {
  using R = typename T::rounding;
  using O = typename T::overflow;
  constexpr int bits = T::total_bits;
  const auto lo = static_cast<std::int64_t>(T::min_raw);
  const auto hi = static_cast<std::int64_t>(T::max_raw);
  const auto to_raw = [&](std::uint64_t u) {
    // the low 1 + I + F bits, sign-extended: every raw value, small inputs stay small
    const auto s = static_cast<std::int64_t>(u);
    if (bits == 64) return s;
    return static_cast<std::int64_t>(s << (64 - bits)) >> (64 - bits);
  };
  static const qformat_context twin_format(format_of<T>());
  const qformat_scope twin_scope(twin_format); // the typed operations do not see it
  while (size >= 17) {
    const std::uint8_t op = data[0] % 6;
    std::uint64_t ua = 0;
    std::uint64_t ub = 0;
    std::memcpy(&ua, data + 1, 8);
    std::memcpy(&ub, data + 9, 8);
    data += 17;
    size -= 17;
    const std::int64_t a = to_raw(ua);
    const std::int64_t b = to_raw(ub);
    if (a < lo || a > hi || b < lo || b > hi) fail("operand mapping", T::format_name(), a, b);
    const T x = T::from_raw(static_cast<typename T::rep>(a));
    const T y = T::from_raw(static_cast<typename T::rep>(b));
    double v = 0; // the operand of a conversion
    const big A = a;
    const big B = b;
    const big scale = test::pow2<big>(T::fraction_bits);
    const fixed_event_counts before = fixed_events();
    T got;
    test::expected<big> want{0, false};
    bool dz = false;
    switch (op) {
    case 0:
      got = x + y;
      want = test::reduce<O>(big(A + B), bits);
      break;
    case 1:
      got = x - y;
      want = test::reduce<O>(big(A - B), bits);
      break;
    case 2:
      got = x * y;
      want = test::reduce<O>(test::round_rational<R>(big(A * B), scale), bits);
      break;
    case 3:
      got = x / y;
      if (b == 0) {
        dz = true;
        want = {a > 0 ? big(hi) : (a < 0 ? big(lo) : big(0)), false};
      } else {
        const big n = A * scale;
        want = test::reduce<O>(b > 0 ? test::round_rational<R>(n, B)
                                     : test::round_rational<R>(big(-n), big(-B)),
                               bits);
      }
      break;
    case 4: { // from any double (the 8 bytes of a, reinterpreted)
      std::memcpy(&v, &ua, 8);
      got = T(v);
      if (std::isnan(v)) {
        if (got.raw() != 0 || fixed_events().invalid != before.invalid + 1)
          fail("NaN conversion", T::format_name(), a, 0);
        if (qvalue(v).raw() != 0) fail("NaN conversion in the twin", T::format_name(), a, 0);
        continue;
      }
      if (std::isinf(v)) {
        want = {v > 0 ? big(hi) : big(lo), true};
      } else {
        big n;
        int k = 0;
        exact_double(v, n, k); // v 2^F = n 2^(F - k)
        const int shift = T::fraction_bits - k;
        const big value = shift >= 0 ? big(n << static_cast<unsigned>(shift)) : n;
        const big den = shift >= 0 ? big(1) : test::pow2<big>(-shift);
        want = test::reduce<O>(test::round_rational<R>(value, den), bits);
      }
      break;
    }
    default: { // to double and back through the reference: exact
      const reference r = to_reference(x);
      if (from_reference<T>(r) != x) fail("reference round trip", T::format_name(), a, b);
      if (bits <= 53 && T(static_cast<double>(x)) != x)
        fail("double round trip", T::format_name(), a, b);
      continue;
    }
    }
    const fixed_event_counts after = fixed_events();
    const auto events = test::event_count<O>(after) - test::event_count<O>(before);
    if (big(static_cast<std::int64_t>(got.raw())) != want.raw)
      fail("value", T::format_name(), a, b);
    if (events != (want.event ? 1U : 0U)) fail("event count", T::format_name(), a, b);
    if ((after.divisions_by_zero - before.divisions_by_zero) != (dz ? 1U : 0U))
      fail("division by zero count", T::format_name(), a, b);
    // the run-time twin: the same bits and the same events
    const qvalue qx = qvalue::from_raw(a);
    const qvalue qy = qvalue::from_raw(b);
    const fixed_event_counts twin_before = fixed_events();
    const qvalue tw = op == 0   ? qx + qy
                      : op == 1 ? qx - qy
                      : op == 2 ? qx * qy
                      : op == 3 ? qx / qy
                                : qvalue(v);
    if (tw.raw() != static_cast<std::int64_t>(got.raw()))
      fail("run-time twin value", T::format_name(), a, b);
    if (fixed_events() - twin_before != after - before)
      fail("run-time twin events", T::format_name(), a, b);
  }
}

using check_fn = void (*)(const std::uint8_t*, std::size_t);
constexpr check_fn formats[] = {
    check_format<counted_fixed<3, 4>>,
    check_format<counted_fixed<3, 4, round_floor, wrap>>,
    check_format<counted_fixed<7, 8, round_nearest_even, checked>>,
    check_format<counted_fixed<0, 15, round_nearest, wrap>>,
    check_format<counted_fixed<15, 16>>,
    check_format<counted_fixed<15, 16, round_floor>>,
    check_format<counted_fixed<15, 16, round_nearest_even, wrap>>,
    check_format<counted_fixed<7, 24, round_floor, checked>>,
    check_format<counted_fixed<0, 31>>,
    check_format<counted_fixed<31, 32>>,
    check_format<counted_fixed<31, 32, round_floor, wrap>>,
    check_format<counted_fixed<15, 48, round_nearest_even>>,
    check_format<counted_fixed<0, 63, round_nearest, wrap>>,
    check_format<counted_fixed<63, 0, round_floor, checked>>,
    check_format<counted_fixed<40, 23>>,
    check_format<counted_fixed<1, 62, round_nearest_even, checked>>,
};

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  formats[data[0] % (sizeof(formats) / sizeof(formats[0]))](data + 1, size - 1);
  return 0;
}
