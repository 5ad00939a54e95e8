#include <qmpc/numerics/scalar_traits.hpp>

#include <cstdio>

int main() {
  using q = qmpc::fixed<15, 16>;
  const q x = qmpc::scalar_traits<q>::from_double(1.5);
  const q y = x * x;
  std::printf("%s %g\n", qmpc::scalar_traits<q>::name(), static_cast<double>(y));
  return static_cast<double>(y) == 2.25 ? 0 : 1;
}
