#pragma once
// The compiled template type of each built-in Q format (events counted) behind the runner
// interface, and the side-by-side closed loop that compares two runners. Compiled once
// (typed_runner.cpp) for the programs that hold the typed formats against the run-time twin and
// against each other: their own sources then instantiate no controller.

#include <qmpc/core/scenario.hpp>
#include <qmpc/verify/runner.hpp>

#include <memory>
#include <string>

namespace qmpc::test {

/// verify::runner_impl<T> for the built-in format T (with counted events) that `spec` names.
/// Throws format_range_error as the runner does when the data do not fit, std::invalid_argument
/// for a format that is not built in.
std::unique_ptr<verify::controller_runner>
make_typed_runner(const scalar_spec& spec, const controller_offline& off,
                  const verify::runner_options& options = {});

/// Runs the scenario's closed loop with both runners side by side (the plant follows `a`) and
/// expects every step's record to be the same: dU, lambda, u, du, sweeps, status, whether it was
/// polished, the last and every sweep's change of lambda, the projection's distance, the
/// active-set trace and the events. Returns the steps that were the same.
int same_loops(const scenario& sc, verify::controller_runner& a, verify::controller_runner& b,
               const std::string& what);

} // namespace qmpc::test
