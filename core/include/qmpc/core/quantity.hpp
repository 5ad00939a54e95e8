#pragma once
// The named quantities of one controller step, which a trace policy sees as they are computed
// (range analysis, certificates). Portable.

#include <cstdint>

namespace qmpc {

enum class quantity : std::uint8_t {
  x,          ///< augmented state [xm(k) - xm(k-1); Cm xm(k)], (2.5.11)
  x_unc,      ///< unconstrained optimum -E^-1 F
  gamma,      ///< constraint bounds g0 + Gu u(k-1) + Gx x(k)
  m_x_unc,    ///< M x_unc
  K,          ///< gamma - M x_unc, (2.5.57)
  w,          ///< T(i,:) lambda - T_ii lambda_i + K_i
  lambda,     ///< a multiplier after its update
  dlambda2,   ///< ||lambda - lambda_prev||^2 of a sweep
  correction, ///< E^-1 M' lambda
  dU,         ///< the move sequence, (2.5.54)
  u,          ///< the applied input
  polish      ///< polish (a remedy): its pivots, factors, solves and slacks
};

inline constexpr int quantity_count = 12;

constexpr const char* to_string(quantity q) {
  switch (q) {
  case quantity::x: return "x";
  case quantity::x_unc: return "x_unc";
  case quantity::gamma: return "gamma";
  case quantity::m_x_unc: return "M x_unc";
  case quantity::K: return "K";
  case quantity::w: return "w";
  case quantity::lambda: return "lambda";
  case quantity::dlambda2: return "dlambda2";
  case quantity::correction: return "E^-1 M' lambda";
  case quantity::dU: return "dU";
  case quantity::u: return "u";
  case quantity::polish: return "polish";
  }
  return "?";
}

} // namespace qmpc
