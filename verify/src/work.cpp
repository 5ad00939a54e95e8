#include <qmpc/verify/check.hpp>
#include <qmpc/verify/work.hpp>

#include <fmt/format.h>

#include <stdexcept>

namespace qmpc::verify {

std::string work_estimate::describe() const {
  if (loops == 0)
    return fmt::format("at most {:.2g} multiply-accumulates in {} QP solves", macs, qps);
  return fmt::format("at most {:.2g} multiply-accumulates in {} closed loops ({} steps)", macs,
                     loops, steps);
}

namespace {

/// Multiply-accumulates of one QP of the scenario: a controller step at the full budget, one
/// sweep, and the exact optimum with its KKT residuals.
struct qp_cost {
  double sweep = 0;
  double step = 0;
  double exact = 0;
  double kkt = 0;
};

qp_cost cost_of(const mpc_problem& pb) {
  const double p = static_cast<double>(pb.model.inputs());
  const double q = static_cast<double>(pb.model.outputs());
  const double nx = static_cast<double>(pb.model.states()) + q;
  const double nu = p * pb.control_horizon;
  double m = 0;
  for (const auto* b : {&pb.limits.du_min, &pb.limits.du_max, &pb.limits.u_min, &pb.limits.u_max})
    m += b->has_value() ? nu : 0;
  for (const auto* b : {&pb.limits.y_min, &pb.limits.y_max})
    m += b->has_value() ? q * pb.prediction_horizon : 0;
  qp_cost c;
  c.sweep = m * (m + 2);                                             // rows, pairs, the norm
  const double outside = nu * (nx + q) + m * (p + nx + nu) + nu * m; // x_unc, K, dU
  c.step = outside + pb.solver.max_sweeps * c.sweep;                 // one controller step
  c.exact = 2 * m * (m * m * m / 3 + m * m) + m * m * nu;            // active set, KKT
  c.kkt = nu * (nu + 2 * m) + m * nu;                                // E dU + F + M' lambda, M dU
  return c;
}

} // namespace

work_estimate estimate_check(const scenario& sc, const check_settings& s,
                             std::size_t representations) {
  const qp_cost c = cost_of(sc.problem);
  const int steps = std::max(s.steps < 0 ? sc.steps : s.steps, 1);
  // the reference loop: its step, the exact optimum, and the run-on to the cap
  const double reference = c.step + c.exact + s.sweep_cap * c.sweep;
  // each representation: its step, the same-budget reference, the exact optimum
  const double per_representation = 2 * c.step + c.exact;
  work_estimate w;
  w.loops = 1 + representations;
  w.steps = static_cast<std::uint64_t>(steps) * w.loops;
  w.macs = steps * (reference + static_cast<double>(representations) * per_representation);
  return w;
}

work_estimate estimate_solve(const scenario& sc, std::size_t representations) {
  const qp_cost c = cost_of(sc.problem);
  work_estimate w;
  w.qps = representations;
  w.macs = static_cast<double>(representations) * (c.step + c.kkt);
  w.lowered_by = "the scenario's solver.max_sweeps or the number of --scalar";
  return w;
}

void require_within(const work_estimate& w, double max_macs, const std::string& option) {
  if (max_macs > 0 && w.macs > max_macs)
    throw over_work_cap(
        fmt::format("expected at most {:.2g} multiply-accumulates, and this run may take {}; "
                    "lower {}, or raise {}",
                    max_macs, w.describe(), w.lowered_by, option));
}

} // namespace qmpc::verify
