#pragma once
// The verification engine: how right the controller is in each representation, against ground
// truth. `qmpc solve`, `check`, `report` and the gate all call it.
//
// Ground truth per step is the exact optimum of the QP at the plant's true state, from the
// active-set solver in reference precision; the arithmetic alone is judged against the same
// procedure (same budget, same QP) run in reference precision; the closed loop is judged
// against the whole loop run in reference precision. All metrics are evaluated in reference
// precision on the exact QP. Each representation's run is traced by its runner (runner.hpp);
// what follows here is compiled once, whatever the scalar.

#include <qmpc/core/kkt.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/core/unfit.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/verify/runner.hpp>
#include <qmpc/verify/verdict.hpp>

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace qmpc::verify {

/// What-if, not in the source: one entry of the controller's offline data multiplied by a factor
/// in every representation (the 50-digit reference keeps the true value), as when a constant is
/// copied wrongly into target code. `matrix` is one of offline_matrix_names().
struct offline_perturbation {
  std::string matrix;
  int row = 1, col = 1; ///< from 1
  double factor = 1;
};

/// Kx, Kr, M, g0, Gu, Gx, Tdual, EinvMt, neg_diag, inv_diag (core/hildreth.hpp).
const std::vector<std::string>& offline_matrix_names();

struct check_settings {
  std::vector<std::string> scalars = {"f64", "f32", "q15.16", "q7.24"};
  std::optional<offline_perturbation> perturb; ///< none by default
  int steps = -1;         ///< closed-loop steps; -1: the scenario's; 0: the single QP at its state
  int sweep_cap = 20000;  ///< limit of the run-on that counts the sweeps the method needs
  double accuracy = 0.01; ///< stated accuracy: applied move within this fraction of its limit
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
  hildreth_status status = hildreth_status::unconstrained_optimal;
  int sweeps = 0;
  bool polished = false; ///< polish: the answer is the polished KKT point
  double last_dlambda2 = 0;
  std::vector<double> dlambda2;   ///< per sweep
  kkt_residuals<double> kkt{};    ///< on the exact QP
  double distance_to_optimum = 0; ///< ||dU - dU*||_inf
  double move_error = 0;    ///< max_j |du_j - du*_j| / smallest |rate limit|: the first move's
  double objective_gap = 0; ///< J(dU) - J(dU*)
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
  double absolute = 0;     ///< max |value - reference|
  double relative = 0;     ///< absolute / range (constraint range, or the reference's span)
  double bits = 0;         ///< -log2(relative): bits of agreement at the range's scale (53 = exact)
  double p99_relative = 0; ///< 99th percentile over the steps of each step's relative divergence
};

struct range_entry {
  quantity_range range;
  double headroom_bits = 0; ///< log2(format limit / max |value|); +inf for unbounded formats
};

using qmpc::unfit_data; // core/unfit.hpp

struct representation_check {
  std::string scalar;
  double format_lowest = 0, format_highest = 0; ///< the format's range (+-inf: unbounded)
  double format_resolution = 0;                 ///< spacing at 1 (float) or LSB (fixed)
  verdict result = verdict::pass;
  std::vector<finding> findings; ///< failures first, then warnings
  std::vector<std::string> warnings;
  std::optional<unfit_data> unfit; ///< set when the format cannot hold the offline data
  double tolerance_in_type = 0;
  int steps = 0;
  int budget_hits = 0;
  int polished_steps = 0; ///< polish: the steps whose answer is the polished KKT point
  percentiles sweeps;
  kkt_residuals<double> worst_kkt{};
  double worst_distance_to_optimum = 0;
  double worst_move_error = 0; ///< the largest step_metrics::move_error (vs settings.accuracy)
  double worst_objective_gap = 0;
  limit_violation worst_du, worst_u;
  bool extra_violation = false; ///< some step breaks a limit beyond the reference's threshold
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
  /// Constrained steps whose exact QP has no feasible point (no move meets every limit): the
  /// active set's answer there is its last point, not an optimum, and what is judged against it
  /// is a distance to that point.
  int infeasible_steps = 0;
  /// The largest KKT residual of the exact solutions, in reference precision: their certificate.
  double reference_kkt_worst = 0;
  std::vector<std::vector<double>> reference_y, reference_u;
  std::vector<representation_check> representations;
};

/// One scenario's check in two phases: the shared part (the exact QP structure, the offline
/// data every representation is rounded from, and the reference loop in 50 digits), computed
/// once at construction; then any number of representations, each independent of the others
/// (check() may run on several threads at once).
class check_session {
public:
  /// Throws setup_error when the problem itself cannot be set up.
  check_session(const scenario& sc, const check_settings& settings);
  ~check_session();
  check_session(const check_session&) = delete;
  check_session& operator=(const check_session&) = delete;

  /// One representation's closed loop, every step judged. A format that cannot hold the
  /// offline data gives a fail verdict naming the value, not an exception.
  [[nodiscard]] representation_check check(const std::string& scalar) const;
  /// The report with the representations given (in the order given).
  [[nodiscard]] check_report report(std::vector<representation_check> representations) const;
  /// The offline data every representation is rounded from (the QP structure and Hildreth's
  /// matrices in 50 digits), prepared once at construction.
  [[nodiscard]] const controller_offline& offline() const;

private:
  struct shared;
  std::unique_ptr<shared> shared_;
  check_report base_;
};

/// Runs the check of a scenario, the representations on `threads` threads (the result does not
/// depend on the count); progress(done, total) counts the closed loops, the reference's first.
/// Throws scalar_name_error for a name that is not a format, setup_error when the problem
/// itself cannot be set up, and cancelled when a stop is asked for (cancel.hpp).
check_report run_check(const scenario& sc, const check_settings& settings, int threads = 1,
                       const std::function<void(std::size_t, std::size_t)>& progress = {});

/// Runs job(i) for i = 0..n-1 on `threads` workers; progress(done, n) is called from the
/// calling thread after each; the first exception a job throws is rethrown once all stop.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& job,
                  const std::function<void(std::size_t, std::size_t)>& progress = {});

nlohmann::json to_json(const check_report& r);
nlohmann::json to_json(const divergence& d);
nlohmann::json to_json(const fixed_event_counts& e);
/// null when the data fits; the matrix, entry, value, the format's range and integer bits
/// otherwise.
nlohmann::json to_json(const std::optional<unfit_data>& u);
/// JSON has no infinity: a non-finite value is written as null.
nlohmann::json finite_or_null(double v);

// ---- one QP (qmpc solve) ---------------------------------------------------------------------

struct solve_result {
  std::string scalar;
  hildreth_status status = hildreth_status::unconstrained_optimal;
  bool converged = false; ///< the stop test passed, or the unconstrained optimum was feasible
  int sweeps = 0;
  double last_dlambda2 = 0;
  double tolerance_in_type = 0; ///< the solver tolerance after rounding into the type
  std::vector<double> dU;
  std::vector<double> lambda;
  kkt_residuals<double> kkt{};
  std::string worst_row; ///< the row with the largest primal violation, if any
  fixed_event_counts events;
  std::vector<std::string> warnings;
  std::optional<unfit_data> unfit; ///< set when the format cannot hold the offline data
};

struct exact_qp {
  matrix<double> E;
  vector<double> F;
  matrix<double> M;
  vector<double> gamma;
  std::vector<std::string> row_names;
};

struct solve_report {
  std::string file;
  std::string name;
  Eigen::Index inputs = 0;
  std::vector<std::string> options; ///< options beyond the seed that are in force, named
  exact_qp qp;
  std::vector<solve_result> results;
};

/// Solves the scenario's QP at its state in each scalar, each answer judged on the exact QP.
solve_report run_solve(const scenario& sc, const std::vector<std::string>& scalars);

/// The tolerance as the type holds it, in words when that defeats the stop test.
std::vector<std::string> tolerance_warnings(const representation_info& info,
                                            const solver_settings& solver);

} // namespace qmpc::verify
