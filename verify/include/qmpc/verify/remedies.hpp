#pragma once
// Remedies side by side: the same check (the same engine, thresholds and judges) run once with
// the seed's settings and once per named remedy, so that each is measured, not assumed: the
// sweeps the method needs for the stated accuracy, and at the budget the applied move's error,
// the worst violations, the budget hits and the verdict, per representation.

#include <qmpc/verify/check.hpp>
#include <qmpc/verify/work.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace qmpc::verify {

/// A named setting of the solver and the controller's options: the seed's own, or a remedy.
struct remedy {
  std::string name; ///< e.g. "seed", "relaxation 1.5", "stop kkt 1e-4", "warm start"
  solver_settings solver;
  controller_options options;
};

/// The seed's settings (as the scenario states them) first, then each remedy alone and one
/// combination (the list and its names: remedies.cpp; `qmpc check --help` prints the names).
std::vector<remedy> default_remedies(const scenario& sc);

/// The names of default_remedies after the seed's, in order, joined by "; ".
std::string remedy_names();

/// The step's cost on a target (filled by the caller that measures it: qmpc check --remedies
/// --target): the instructions of the closed loop's step with the most sweeps, counted in QEMU.
struct remedy_cost {
  std::string target;
  std::string representation;
  std::uint64_t instructions = 0;
  double modelled_cycles = 0; ///< from ARM's instruction timing tables
  double clock_mhz = 0;       ///< the clock the time is modelled at
  double step_us = 0;         ///< the modelled time (target::modelled_us)
  bool bits_match = false;    ///< the target computed the host's bits
};

struct remedy_result {
  remedy setting;
  check_report report;
  std::optional<remedy_cost> cost;
};

/// The scenario with the remedy's solver settings and options in place of its own.
scenario with_remedy(const scenario& sc, const remedy& r);

/// Runs the check of `sc` once per remedy (each with the scenario's own problem, only the
/// solver settings and options replaced), the representations on `threads` threads.
std::vector<remedy_result> compare_remedies(const scenario& sc, const check_settings& settings,
                                            const std::vector<remedy>& remedies, int threads = 1);

/// The bound of compare_remedies (work.hpp): each remedy's check at its own solver settings, and
/// with `measured` each setting's closed loop recorded for the target (target::measure_remedies).
work_estimate estimate_remedies(const scenario& sc, const check_settings& settings,
                                const std::vector<remedy>& remedies, bool measured);

/// The comparison as JSON: per remedy its settings and, per representation, the figures above.
nlohmann::json to_json(const std::vector<remedy_result>& r);

} // namespace qmpc::verify
