// One QP at a scenario's state in each representation, judged on the exact QP (qmpc solve).

#include "engine_util.hpp"

#include <qmpc/verify/cancel.hpp>
#include <qmpc/verify/check.hpp>

#include <fmt/format.h>

namespace qmpc::verify {
namespace {

using detail::to_std;

solve_result solve_in(const std::string& name, const scenario& sc, const controller_offline& off,
                      const qp_structure<R>& s, const qp_instance<R>& exact) {
  const scalar_spec spec = parse_scalar_name(name);
  solve_result out;
  out.scalar = spec.canonical_name();
  std::unique_ptr<controller_runner> runner;
  try {
    runner = make_runner(spec, off, {false, false});
  } catch (const format_range_error& e) {
    out.unfit = unfit_from(e, spec);
    out.warnings.push_back(out.unfit->sentence());
    return out;
  }
  out.tolerance_in_type = runner->info().tolerance_in_type;
  out.warnings = tolerance_warnings(runner->info(), sc.problem.solver);
  step_record rec;
  runner->solve(matrix_cast<R>(sc.x), matrix_cast<R>(sc.reference), matrix_cast<R>(sc.u_prev), rec);
  out.events = rec.events;
  out.status = rec.status;
  out.converged = rec.status != hildreth_status::budget_exhausted;
  out.sweeps = rec.sweeps;
  out.last_dlambda2 = rec.last_dlambda2;
  out.dU = to_std(rec.dU);
  out.lambda = to_std(rec.lambda);
  // judged on the exact QP, in reference precision, with the values the type computed
  const kkt_residuals<R> k = kkt(exact, rec.dU, rec.lambda);
  out.kkt = detail::in_double(k);
  if (out.kkt.primal_violation > 0) {
    const vector<R> slack = exact.M * rec.dU - exact.gamma;
    Eigen::Index worst = 0;
    slack.maxCoeff(&worst);
    out.worst_row = s.constraints.labels[static_cast<std::size_t>(worst)].name();
  }
  if (rec.status == hildreth_status::budget_exhausted)
    out.warnings.push_back(fmt::format(
        "{} sweeps did not meet the stop test (last ||dlambda||^2 = {:.3g}, tolerance {:g})",
        sc.problem.solver.max_sweeps, out.last_dlambda2, sc.problem.solver.tolerance));
  if (out.kkt.primal_violation > 0)
    out.warnings.push_back(
        fmt::format("dU violates {} by {:.3g}", out.worst_row, out.kkt.primal_violation));
  if (out.events.total() > 0)
    out.warnings.push_back(fmt::format(
        "fixed-point events: {} saturations, {} wraps, {} divisions by zero, {} invalid, {} "
        "checked overflows",
        out.events.saturations, out.events.wraps, out.events.divisions_by_zero, out.events.invalid,
        out.events.checked_overflows));
  return out;
}

} // namespace

solve_report run_solve(const scenario& sc, const std::vector<std::string>& scalars) {
  for (const auto& name : scalars) (void)parse_scalar_name(name);
  solve_report rep;
  rep.file = sc.file;
  rep.name = sc.name;
  rep.inputs = sc.problem.model.inputs();
  rep.options = options_in_force(sc.problem);
  const controller_offline off = prepare_controller(sc.problem, false);
  const qp_structure<R>& s = off.qp;
  const qp_instance<R> exact =
      instantiate(s, matrix_cast<R>(sc.x), matrix_cast<R>(sc.reference), matrix_cast<R>(sc.u_prev));
  rep.qp = {matrix_cast<double>(exact.E),
            matrix_cast<double>(exact.F),
            matrix_cast<double>(exact.M),
            matrix_cast<double>(exact.gamma),
            {}};
  for (const auto& l : s.constraints.labels) rep.qp.row_names.push_back(l.name());
  for (const std::string& name : scalars) {
    throw_if_cancelled();
    rep.results.push_back(solve_in(name, sc, off, s, exact));
  }
  return rep;
}

} // namespace qmpc::verify
