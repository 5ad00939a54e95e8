// A type without qmpc::scalar_traits cannot run the controller. With QMPC_COMPILE_FAIL defined
// this must not compile, and the compiler must say why; without it, the same file compiles.
#include <qmpc/core/hildreth_step.hpp>

struct not_a_scalar {
  double v = 0;
  not_a_scalar() = default;
  explicit not_a_scalar(int i) : v(i) {}
  friend not_a_scalar operator+(not_a_scalar a, not_a_scalar b) { return {a.v + b.v}; }
  friend not_a_scalar operator-(not_a_scalar a, not_a_scalar b) { return {a.v - b.v}; }
  friend not_a_scalar operator*(not_a_scalar a, not_a_scalar b) { return {a.v * b.v}; }
  not_a_scalar operator-() const { return not_a_scalar{-v}; }
  friend bool operator<(not_a_scalar a, not_a_scalar b) { return a.v < b.v; }
  not_a_scalar(double d) : v(d) {}
};

int main() {
#ifdef QMPC_COMPILE_FAIL
  const qmpc::hildreth_view<not_a_scalar> d{};
  const qmpc::hildreth_buffers<not_a_scalar> b{};
  const not_a_scalar* none = nullptr;
  (void)qmpc::hildreth_step(d, b, none, none, none, false);
#endif
  return qmpc::scalar<double> ? 0 : 1;
}
