#pragma once
// `qmpc check`: how right the controller is in each representation, against ground truth.
//
// Ground truth per step is the exact optimum of the QP at the plant's true state, from the
// active-set solver in reference precision; the arithmetic alone is judged against the same
// procedure (same budget, same QP) run in reference precision; the closed loop is judged
// against the whole loop run in reference precision. All metrics are evaluated in reference
// precision on the exact QP.

#include <qmpc/core/kkt.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/instrumented.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace qmpc::reports {

struct check_settings {
  std::vector<std::string> scalars = {"f64", "f32", "q15.16", "q7.24"};
  int steps = -1;         ///< closed-loop steps; -1: the scenario's; 0: the single QP at its state
  int sweep_cap = 20000;  ///< limit of the run-on that counts the sweeps the method needs
  double accuracy = 0.01; ///< stated accuracy: applied move within this fraction of its limit
};

/// The thresholds behind a verdict, shown with it.
struct verdict_thresholds {
  double fail_divergence = 0.01; ///< applied u differs from the reference loop by > 1% of range
  double fail_extra_violation = 0.01; ///< violates a limit by > 1% more than the reference does
  double warn_divergence = 0.001;     ///< > 0.1% of range
  double warn_violation = 0.01;       ///< applied move beyond a limit by > 1% of the limit
};

/// The worst violation of a limit by an applied move.
struct limit_violation {
  double amount = 0;   ///< physical units, > 0 when violated
  double fraction = 0; ///< amount / |limit| (or / range when the limit is 0)
  std::string row;     ///< e.g. "du_max[input 1]"
  int step = -1;
};

/// One representation at one step.
struct step_metrics {
  int k = 0;
  std::string status;
  int sweeps = 0;
  double last_dlambda2 = 0;
  std::vector<double> dlambda2;                       ///< per sweep
  kkt_residuals<double> kkt{};                        ///< on the exact QP
  double distance_to_optimum = 0;                     ///< ||dU - dU*||_inf
  double objective_gap = 0;                           ///< J(dU) - J(dU*)
  double du_violation = 0, du_violation_fraction = 0; ///< applied move vs rate limits
  double u_violation = 0, u_violation_fraction = 0;   ///< applied input vs input limits
  double reference_du_violation_fraction = 0;         ///< the same-budget reference on the same QP
  double reference_u_violation_fraction = 0;
  double divergence_dU = 0; ///< vs the same-budget reference on the same QP
  double divergence_lambda = 0;
  int active_set_departure = -1; ///< first sweep whose active set differs from the reference's
  int active_rows = 0;           ///< rows with lambda > 0
  int active_rows_optimum = 0;   ///< rows with lambda* > 0 at the exact optimum
  bool degenerate_optimum = false;
  std::vector<double> y, u, du;
  fixed_event_counts events;
};

struct percentiles {
  double p50 = 0, p90 = 0, p99 = 0, max = 0;
};

/// Nearest-rank percentiles of `values` (all zero when empty).
percentiles percentiles_of(std::vector<double> values);

struct divergence {
  double absolute = 0; ///< max |value - reference|
  double relative = 0; ///< absolute / range (constraint range, or the reference's span)
  double bits = 0;     ///< -log2(relative): bits of agreement at the range's scale (53 = exact)
};

struct range_entry {
  quantity_range range;
  double headroom_bits = 0; ///< log2(format limit / max |value|); +inf for unbounded formats
};

struct representation_check {
  std::string scalar;
  double format_lowest = 0, format_highest = 0; ///< the format's range (+-inf: unbounded)
  double format_resolution = 0;                 ///< spacing at 1 (float) or LSB (fixed)
  std::string verdict;                          ///< "pass", "warn" or "fail"
  std::vector<std::string> reasons;
  std::vector<std::string> warnings;
  double tolerance_in_type = 0;
  int steps = 0;
  int budget_hits = 0;
  percentiles sweeps;
  kkt_residuals<double> worst_kkt{};
  double worst_distance_to_optimum = 0;
  double worst_objective_gap = 0;
  limit_violation worst_du, worst_u;
  double worst_divergence_dU = 0, worst_divergence_lambda = 0;
  int first_active_set_departure = -1; ///< sweep, over all steps (-1: never)
  int first_departure_step = -1;
  divergence loop_y, loop_u; ///< closed loop vs the reference loop
  fixed_event_counts events;
  bool non_finite = false;
  std::vector<range_entry> ranges;
  std::vector<step_metrics> per_step;
};

struct check_report {
  std::string file, name;
  int steps = 0; ///< 0: single QP
  int max_sweeps = 40;
  double tolerance = 1e-7;
  std::vector<std::string> options;
  verdict_thresholds thresholds;
  check_settings settings;
  /// On the reference loop's QPs: the sweeps Hildreth needs (in reference precision) to bring
  /// the applied move within `accuracy` of its limit of the exact optimum; capped ones count
  /// as the cap.
  percentiles sweeps_needed;
  int sweeps_needed_capped = 0;
  int constrained_steps = 0;
  int degenerate_steps = 0;
  /// The largest KKT residual of the exact solutions, in reference precision: their certificate.
  double reference_kkt_worst = 0;
  std::vector<std::vector<double>> reference_y, reference_u;
  std::vector<representation_check> representations;
};

check_report run_check(const scenario& sc, const check_settings& settings);
nlohmann::json to_json(const check_report& r);
nlohmann::json to_json(const divergence& d);
/// JSON has no infinity: a non-finite value is written as null.
nlohmann::json finite_or_null(double v);
std::string to_text(const check_report& r);

} // namespace qmpc::reports
