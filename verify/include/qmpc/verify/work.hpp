#pragma once
// How much a check or a report can cost, known before it starts: an upper bound on the
// multiply-accumulates of every closed loop it runs (the controller's sweeps at the full budget,
// the same-budget reference, the exact optimum, and the reference's run-on to the sweep cap),
// with the scenario's solver options (the relaxed or two-sided update, the KKT stop test, the
// polish, the warm start). It leaves out the one-time preparation of the QP's matrices in 50
// digits, which grows with the dimensions, not with the budget or the steps. The bound is what
// --max-work caps: a run over it is refused before any work is done.

#include <qmpc/core/scenario.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace qmpc::verify {

struct check_settings;

struct work_estimate {
  std::uint64_t loops = 0; ///< closed loops (a check's reference and representations, certify's)
  std::uint64_t steps = 0; ///< controller steps over all loops
  std::uint64_t qps = 0;   ///< single QPs solved outside any loop (qmpc solve, certify's samples)
  double macs = 0;         ///< upper bound on the multiply-accumulates
  /// what lowers the bound, for the message of a refused run
  std::string lowered_by = "--steps, --sweep-cap, --monte-carlo or the scenario's "
                           "solver.max_sweeps";

  work_estimate& operator+=(const work_estimate& o) {
    loops += o.loops;
    steps += o.steps;
    qps += o.qps;
    macs += o.macs;
    return *this;
  }
  /// "at most 4.3e+09 multiply-accumulates in 5 closed loops (750 steps)", "... in 3 QP
  /// solves", or "... in 4352 QP solves and 1 closed loop (150 steps)"
  [[nodiscard]] std::string describe() const;
};

/// The bound for one check of `sc` with these settings and `representations` representations.
work_estimate estimate_check(const scenario& sc, const check_settings& s,
                             std::size_t representations);

/// The bound for qmpc solve: the QP at the scenario's state in `representations`
/// representations, each at its full sweep budget with the scenario's solver options, and its
/// KKT residuals on the exact QP. Like the check's bound it leaves out the one-time preparation
/// (the QP's matrices in 50 digits: polynomial in the dimensions, not in the budget).
work_estimate estimate_solve(const scenario& sc, std::size_t representations);

/// The bound for qmpc certify's runs of the step (the seed's step, which is all it certifies): at
/// `sampled` inputs of the envelope (proofs::sampled_inputs) and at each step of the scenario's
/// closed loop, at the full budget, and each closed-loop step's a-posteriori judgement in exact
/// rationals (the QP's F and gamma at its inputs, J(dU), the dual function, the rows'
/// violations, the distance bound), twice with `self_check` (the certificate's check before it
/// is written). It leaves out the derivation of the bounds and the word's splits, in exact
/// rationals, which grow with the dimensions, not with the budget or the steps.
work_estimate estimate_certify(const scenario& sc, std::uint64_t sampled, bool self_check);

/// The bound for one representation's closed loop with no judging: every step at the full budget
/// (the host's record of the steps a target then runs, target::measure_step).
work_estimate estimate_loop(const scenario& sc);

/// A run refused because its bound exceeds the cap; what() says what to change.
class over_work_cap : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// Throws over_work_cap saying what to change when the bound exceeds `max_macs` (0: no cap).
void require_within(const work_estimate& w, double max_macs, const std::string& option);

} // namespace qmpc::verify
