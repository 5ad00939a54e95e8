#pragma once
// The part of verification that depends on the scalar, behind one interface: a controller in
// one representation that runs a closed loop (or one QP) and records, exactly, what the judge
// needs. Everything else (exact optimum, KKT, violations, divergence, verdicts) is ordinary
// code compiled once (check.hpp).
//
// Every name the parser accepts gets a runner: f64, f32, f16, bf16 and mp50 as their own types,
// every Q format through the run-time twin qvalue (bit-identical to fixed<I, F, R, O>).

#include <qmpc/core/controller.hpp>
#include <qmpc/core/quantity.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/scalar_names.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace qmpc::verify {

using R = reference;

/// What a representation is: its name and range, and the scenario's tolerance rounded into it.
struct representation_info {
  std::string name; ///< canonical, e.g. "q15.16"
  scalar_spec spec;
  scalar_kind kind = scalar_kind::binary_float;
  double lowest = 0, highest = 0;   ///< the format's range (+-inf: unbounded)
  double resolution = 0;            ///< spacing at 1 (float) or LSB (fixed)
  double tolerance_in_type = 0;     ///< the solver's tolerance after rounding into the type
  double kkt_tolerance_in_type = 0; ///< solver.kkt_tolerance after rounding into the type
};

/// One controller step (or one QP), recorded exactly.
struct step_record {
  hildreth_status status = hildreth_status::unconstrained_optimal;
  int sweeps = 0;
  /// The sweeps that a target's step computes for this QP: the typed format without a trace and
  /// without counted events, which in a Q format whose accumulator saturates ends the sweeps
  /// once one leaves every lambda_i as it was (repeats_are_exact, core/hildreth_step.hpp);
  /// `sweeps` otherwise. (The runner's own step, which traces, computes `sweeps`.)
  int computed_sweeps = 0;
  bool polished = false; ///< polish: the answer is the polished KKT point
  double last_dlambda2 = 0;
  double projection_distance = 0;
  std::vector<double> dlambda2;                  ///< ||dlambda||^2 after each sweep
  std::vector<std::uint64_t> active_fingerprint; ///< after each sweep: hash of rows with lambda > 0
  vector<R> u_prev;                              ///< u(k-1) as the step had it, in the type
  vector<R> dU, lambda;                          ///< the solver's answer
  vector<R> u, du;                               ///< applied input and move (controller steps)
  /// fixed-point events during the step, the rounding of its measured state into the type
  /// included (and in the first step after start, that of the loop's starting values)
  fixed_event_counts events;
};

/// The values a named quantity took, and the fixed-point events while computing it.
struct quantity_range {
  std::string name;
  double min = 0, max = 0; ///< +inf / -inf before the first finite value
  std::uint64_t count = 0;
  std::uint64_t non_finite = 0;
  /// the events since the previous observation of the same call (start, step or solve: each
  /// begins afresh, so another runner's never count), attributed to this one; the rounding of a
  /// call's inputs into the type goes to its first quantity
  fixed_event_counts events;
};

/// A named array as the representation stores it: raw bit patterns (a Q format's integer, a
/// float's IEEE bits), row-major.
struct raw_array {
  std::string name; ///< the member of controller_view / hildreth_view it fills
  int rows = 0, cols = 0;
  std::vector<std::int64_t> bits;
};

/// The controller as a target holds it, bit for bit: the offline data rounded into the type and
/// the state between two steps. What `qmpc export` writes and a target build runs.
struct controller_image {
  step_dims dims;
  std::vector<raw_array> data; ///< Kx, Kr, M, g0, Gu, Gx, Tdual, neg_diag, inv_diag, EinvMt,
                               ///< Cm, du_lo, du_hi, u_lo, u_hi (two-sided rows: and pair_T)
  std::int64_t tolerance = 0;  ///< the stop test's tolerance in the type
  int max_sweeps = 0;
  dual_update update = dual_update::incremental;
  bool relaxed = false;
  std::int64_t omega = 0; ///< the relaxation factor in the type
  stop_rule stop = stop_rule::dlambda;
  std::int64_t kkt_tolerance = 0;
  std::int64_t lambda_guard = 0; ///< fixed point: hildreth_view::lambda_guard
  bool warm_start = false;
  bool project_applied_move = false;
  std::vector<int> shift_from;         ///< the shifted warm start's map (empty: none)
  std::vector<int> partner;            ///< two-sided rows: hildreth_view::partner (empty: off)
  std::vector<int> pair_rows, pair_of; ///< two-sided rows: hildreth_view's (data holds pair_T)
  int polish_rounds = 0;               ///< polish: hildreth_view::polish_rounds (0: off)
  std::int64_t polish_pivot = 0;
  std::vector<std::int64_t> xm_prev, u_prev, lambda, r; ///< the state the next step starts from
  std::vector<std::int64_t> xm, dU;                     ///< the last step's input and move sequence
  [[nodiscard]] const raw_array& array(const std::string& name) const;
};

/// A controller in one representation.
class controller_runner {
public:
  virtual ~controller_runner() = default;
  [[nodiscard]] virtual const representation_info& info() const = 0;
  /// Starts a closed loop at xm(-1) and u(-1) with reference r (rounded into the type here).
  virtual void start(const vector<R>& xm_prev, const vector<R>& u_prev, const vector<R>& r) = 0;
  /// One step at the plant state xm(k) (rounded into the type first).
  virtual void step(const vector<R>& xm, step_record& out) = 0;
  /// One QP at the augmented state x, reference r and u(k-1), without the controller.
  virtual void solve(const vector<R>& x, const vector<R>& r, const vector<R>& u_prev,
                     step_record& out) = 0;
  /// The ranges of the named quantities over the runner's loops and QPs, in order of first
  /// sight.
  [[nodiscard]] virtual std::vector<quantity_range> ranges() const = 0;
  /// The offline data and the state as raw bits (after step(): its input and answer too).
  [[nodiscard]] virtual controller_image image() const = 0;
};

struct runner_options {
  bool record_ranges = true; ///< trace every named quantity (off for the reference loop)
  bool record_sweeps = true; ///< the per-sweep history (dlambda2, active-set fingerprints)
};

/// A runner for the named representation over the offline data. Throws format_range_error when
/// the format cannot hold the offline data, scalar_name_error for a name that is not a format.
std::unique_ptr<controller_runner> make_runner(const scalar_spec& spec,
                                               const controller_offline& off,
                                               const runner_options& options = {});

} // namespace qmpc::verify
