#pragma once
// The online step's options that the host's settings name too (portable: no host header).

#include <cstdint>

namespace qmpc {

/// How a sweep gets T(i,:) lambda for row i.
///  - incremental (the default): g = T lambda is kept up to date, and column i of T is added
///    times the change of lambda_i only when lambda_i changes. In fixed point g is held in the
///    exact wide accumulator, so every w is the same integer as with `full` and the step
///    computes the same bits (a guard falls back to `full` for the rest of the step before an
///    accumulator could overflow: lambda_guard). In floating point g carries the rounding of
///    its updates: tests/dual_update_test.cpp states the bound and checks it.
///  - full: every w from scratch, T(i,:) lambda over all m entries, as (2.5.58) is written.
enum class dual_update : std::uint8_t { incremental, full };

/// When the sweeps stop before the budget.
///  - dlambda (the seed): ||lambda - lambda_prev||^2 < tolerance. Small steps are not
///    optimality: the sweeps can stop far from the optimum, or never stop at it.
///  - kkt: every row's KKT residual, in the row's own units, below kkt_tolerance: with
///    s = gamma - M dU = (T lambda + K) the slack of each row, |s_i| on a row with lambda_i > 0
///    (complementarity) and max(0, -s_i) on the others (feasibility). A named remedy.
enum class stop_rule : std::uint8_t { dlambda, kkt };

constexpr const char* to_string(stop_rule s) { return s == stop_rule::dlambda ? "dlambda" : "kkt"; }

constexpr const char* to_string(dual_update u) {
  return u == dual_update::incremental ? "incremental" : "full";
}

} // namespace qmpc
