// Two Q formats do not mix implicitly. With QMPC_COMPILE_FAIL defined this must not compile, and
// the compiler must say why; without it, the same file compiles.
#include <qmpc/numerics/fixed.hpp>

int main() {
  const qmpc::fixed<15, 16> a(1.0);
  const qmpc::fixed<7, 24> b(0.5);
  const auto same = a + a;
  const auto converted = a + qmpc::fixed<15, 16>(b);
#ifdef QMPC_COMPILE_FAIL
  const auto mixed = a * b;
  (void)mixed;
#endif
  return same == converted ? 1 : 0;
}
