// A type whose scalar_traits lack a member the `scalar` concept requires (here the rounding of
// the accumulator) cannot run the controller. With QMPC_COMPILE_FAIL defined this must not
// compile, and the compiler must say why; without it, the same file compiles.
#include <qmpc/core/hildreth_step.hpp>

struct half_done {
  double v = 0;
  half_done() = default;
  explicit half_done(int i) : v(i) {}
  explicit half_done(double d) : v(d) {}
  friend half_done operator+(half_done a, half_done b) { return half_done(a.v + b.v); }
  friend half_done operator-(half_done a, half_done b) { return half_done(a.v - b.v); }
  friend half_done operator*(half_done a, half_done b) { return half_done(a.v * b.v); }
  half_done operator-() const { return half_done(-v); }
  friend bool operator<(half_done a, half_done b) { return a.v < b.v; }
};

template <>
struct qmpc::scalar_traits<half_done> {
  using accumulator = half_done;
  static constexpr scalar_kind kind = scalar_kind::binary_float;
  static constexpr int precision_bits = 53;
  static const char* name() { return "half_done"; }
  static half_done from_double(double x) { return half_done(x); }
  static double to_double(half_done x) { return x.v; }
  static double resolution() { return 0x1p-52; }
  static double lowest() { return -1e308; }
  static double highest() { return 1e308; }
  static double default_tolerance() { return 1e-7; }
  static accumulator zero_accumulator() { return half_done(0); }
  static void mac(accumulator& acc, half_done a, half_done b) { acc = acc + a * b; }
  static bool is_finite(half_done) { return true; }
  // no round(accumulator)
};

int main() {
  static_assert(!qmpc::scalar<half_done>);
#ifdef QMPC_COMPILE_FAIL
  const qmpc::hildreth_view<half_done> d{};
  const qmpc::hildreth_buffers<half_done> b{};
  const half_done* none = nullptr;
  (void)qmpc::hildreth_step(d, b, none, none, none, false);
#endif
  return 0;
}
