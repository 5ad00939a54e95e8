#include <qmpc/verify/check.hpp>
#include <qmpc/verify/work.hpp>

#include <fmt/format.h>

#include <stdexcept>

namespace qmpc::verify {

std::string work_estimate::describe() const {
  return fmt::format("at most {:.2g} multiply-accumulates in {} closed loops ({} steps)", macs,
                     loops, steps);
}

work_estimate estimate_check(const scenario& sc, const check_settings& s,
                             std::size_t representations) {
  const mpc_problem& pb = sc.problem;
  const double p = static_cast<double>(pb.model.inputs());
  const double q = static_cast<double>(pb.model.outputs());
  const double nx = static_cast<double>(pb.model.states()) + q;
  const double nu = p * pb.control_horizon;
  double m = 0;
  for (const auto* b : {&pb.limits.du_min, &pb.limits.du_max, &pb.limits.u_min, &pb.limits.u_max})
    m += b->has_value() ? nu : 0;
  for (const auto* b : {&pb.limits.y_min, &pb.limits.y_max})
    m += b->has_value() ? q * pb.prediction_horizon : 0;
  const double sweep = m * (m + 2);                                  // rows, pairs, the norm
  const double outside = nu * (nx + q) + m * (p + nx + nu) + nu * m; // x_unc, K, dU
  const double step = outside + pb.solver.max_sweeps * sweep;        // one controller step
  const double exact = 2 * m * (m * m * m / 3 + m * m) + m * m * nu; // active set, KKT
  const int steps = std::max(s.steps < 0 ? sc.steps : s.steps, 1);
  // the reference loop: its step, the exact optimum, and the run-on to the cap
  const double reference = step + exact + s.sweep_cap * sweep;
  // each representation: its step, the same-budget reference, the exact optimum
  const double per_representation = 2 * step + exact;
  work_estimate w;
  w.loops = 1 + representations;
  w.steps = static_cast<std::uint64_t>(steps) * w.loops;
  w.macs = steps * (reference + static_cast<double>(representations) * per_representation);
  return w;
}

void require_within(const work_estimate& w, double max_macs, const std::string& option) {
  if (max_macs > 0 && w.macs > max_macs)
    throw over_work_cap(
        fmt::format("expected at most {:.2g} multiply-accumulates, and this run may take {}; "
                    "lower --steps, --sweep-cap, --monte-carlo or the scenario's "
                    "solver.max_sweeps, or raise {}",
                    max_macs, w.describe(), option));
}

} // namespace qmpc::verify
