#pragma once
// Printing of fixed-point values with their raw bits, for test failures and diagnostics.

#include <qmpc/numerics/fixed.hpp>

#include <cstdint>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

namespace qmpc {

/// "-1.25 (raw -0x14000 = -81920, q15.16)"
template <int I, int F, class R, class O, class E>
std::string describe(const fixed<I, F, R, O, E>& x) {
  const auto raw = static_cast<std::int64_t>(x.raw());
  const std::uint64_t mag =
      raw < 0 ? 0 - static_cast<std::uint64_t>(raw) : static_cast<std::uint64_t>(raw);
  std::ostringstream s;
  s << std::setprecision(17) << static_cast<double>(x) << " (raw " << (raw < 0 ? "-" : "") << "0x"
    << std::hex << mag << std::dec << " = " << raw << ", " << fixed<I, F, R, O, E>::format_name()
    << ")";
  return s.str();
}

template <int I, int F, class R, class O, class E>
std::ostream& operator<<(std::ostream& os, const fixed<I, F, R, O, E>& x) {
  return os << describe(x);
}

/// googletest's printer.
template <int I, int F, class R, class O, class E>
void PrintTo(const fixed<I, F, R, O, E>& x, std::ostream* os) {
  *os << describe(x);
}

} // namespace qmpc
