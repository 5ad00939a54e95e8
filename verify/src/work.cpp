#include <qmpc/verify/check.hpp>
#include <qmpc/verify/work.hpp>

#include <fmt/format.h>

#include <stdexcept>

namespace qmpc::verify {

std::string work_estimate::describe() const {
  const std::string solves = fmt::format("{} QP solve{}", qps, qps == 1 ? "" : "s");
  if (loops == 0) return fmt::format("at most {:.2g} multiply-accumulates in {}", macs, solves);
  const std::string in_loops =
      fmt::format("{} closed loop{} ({} steps)", loops, loops == 1 ? "" : "s", steps);
  if (qps == 0) return fmt::format("at most {:.2g} multiply-accumulates in {}", macs, in_loops);
  return fmt::format("at most {:.2g} multiply-accumulates in {} and {}", macs, solves, in_loops);
}

namespace {

/// Multiply-accumulates (products and quotients) of one QP of the scenario: a controller step
/// at the full budget with the scenario's solver options, one sweep, and the exact optimum with
/// its KKT residuals. Per row of a sweep: its sum T(i,:) lambda (m, kept up to date as lambda
/// changes in the incremental update), its own term, w / T_ii and the stop test's square; one
/// more for the relaxed update or the pair's cross term (two-sided rows), and the KKT stop
/// test's m sums a sweep. A warm start sums T lambda once (incremental update). The polish:
/// each round factors at most nu of the guessed rows (each against at most nu rows), solves,
/// and sums the slacks; its rounding test (floating point) sums once more.
struct qp_cost {
  double rows = 0;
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
  const auto m = static_cast<double>(constraint_row_count(pb));
  const solver_settings& st = pb.solver;
  const bool extra_term = st.relaxation != 1 || st.two_sided;
  qp_cost c;
  c.rows = m;
  c.sweep = m * (m + 3 + (extra_term ? 1 : 0)) + (st.stop == stop_rule::kkt ? m * m : 0);
  const double outside = nu * (nx + q) + m * (p + nx + nu) + nu * m; // x_unc, K, dU
  const double polish_round = (m + nu + 1) * (nu * nu + 2 * nu) + 2 * nu * nu + 2 * nu + nu * m;
  const double polish =
      st.polish_rounds > 0 ? st.polish_rounds * polish_round + nu * nu + nu + m * (2 * nu + 1) : 0;
  const double warm = pb.options.warm_start ? m * m : 0;
  c.step = outside + warm + st.max_sweeps * c.sweep + polish; // one controller step
  c.exact = 2 * m * (m * m * m / 3 + m * m) + m * m * nu;     // active set, KKT
  c.kkt = nu * (nu + 2 * m) + m * nu;                         // E dU + F + M' lambda, M dU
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
  w.lowered_by = c.rows > 0 ? "the scenario's solver.max_sweeps or the number of --scalar"
                            : "the number of --scalar";
  return w;
}

work_estimate estimate_certify(const scenario& sc, std::uint64_t sampled, bool self_check) {
  const mpc_problem& pb = sc.problem;
  const qp_cost c = cost_of(pb);
  const double p = static_cast<double>(pb.model.inputs());
  const double q = static_cast<double>(pb.model.outputs());
  const double nx = static_cast<double>(pb.model.states()) + q;
  const double nu = p * pb.control_horizon;
  const double m = c.rows;
  // F = Fx x + Fr r, gamma = g0 + Gu u(k-1) + Gx x, J = dU' (E dU / 2 + F), z = F + M' lambda,
  // z' H z and its half, lambda' gamma, M dU - gamma
  const double posteriori =
      nu * (nx + q) + m * (p + nx) + 2 * nu * (nu + 1) + nu + 2 * m * nu + m + 1;
  // the distance bound: its test b b mu < 2 gap, and at most two refinements of b (each 1.001 b
  // + 2^-64 and the test again): b starts from the double square root, within a few units in
  // the last place of the root while gap and mu are normal doubles, which one refinement covers
  const double distance = 3 + 2 * 5;
  // the self-check before the file is written judges each step again and tests the bound once
  const double per_loop_step = posteriori + distance + (self_check ? posteriori + 3 : 0);
  const int steps = std::max(sc.steps, 0);
  work_estimate w;
  w.qps = sampled;
  w.loops = 1;
  w.steps = static_cast<std::uint64_t>(steps);
  w.macs = (static_cast<double>(sampled) + steps) * c.step + steps * per_loop_step;
  w.lowered_by = "--samples or the scenario's solver.max_sweeps (or leave the corners out with "
                 "--no-corners)";
  return w;
}

work_estimate estimate_loop(const scenario& sc) {
  const int steps = std::max(sc.steps, 0);
  work_estimate w;
  w.loops = 1;
  w.steps = static_cast<std::uint64_t>(steps);
  w.macs = steps * cost_of(sc.problem).step;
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
