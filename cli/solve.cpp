#include "solve.hpp"

#include <qmpc/core/hildreth.hpp>
#include <qmpc/numerics/builtin_scalars.hpp>
#include <qmpc/numerics/tolerance.hpp>

#include <fmt/format.h>

#include <cmath>

namespace qmpc::cli {
namespace {

std::vector<double> to_std(const vector<double>& v) { return {v.data(), v.data() + v.size()}; }

template <class S>
vector<double> to_double_vector(const vector<S>& v) {
  return matrix_cast<double>(v);
}

template <scalar T>
solve_result solve_in(const scenario& sc, const qp_structure<reference>& s,
                      const qp_instance<reference>& exact) {
  solve_result out;
  out.scalar = scalar_traits<T>::name();
  const tolerance_in_type tol = check_tolerance<T>(sc.problem.solver.tolerance);
  out.tolerance_in_type = tol.value;
  out.warnings = tol.warnings;
  const fixed_event_scope scope;
  const hildreth_data<T> data = make_hildreth_data<T>(s, sc.problem.solver);
  hildreth_workspace<T> ws(data);
  const vector<T> x = matrix_cast<T>(sc.x);
  const vector<T> r = matrix_cast<T>(sc.reference);
  const vector<T> u_prev = matrix_cast<T>(sc.u_prev);
  const hildreth_status st = hildreth_online(data, ws, x, r, u_prev, false);
  out.events = scope.counts();
  out.status = to_string(st);
  out.converged = st != hildreth_status::budget_exhausted;
  out.sweeps = ws.sweeps;
  out.last_dlambda2 = scalar_traits<T>::to_double(ws.last_dlambda2);
  out.dU = to_std(to_double_vector(ws.dU));
  out.lambda = to_std(to_double_vector(ws.lambda));
  // judged on the exact QP, in reference precision, with the values the type computed
  const vector<reference> dU = matrix_cast<reference>(ws.dU);
  const vector<reference> lambda = matrix_cast<reference>(ws.lambda);
  const kkt_residuals<reference> k = kkt(exact, dU, lambda);
  out.kkt = {scalar_traits<reference>::to_double(k.stationarity),
             scalar_traits<reference>::to_double(k.primal_violation),
             scalar_traits<reference>::to_double(k.dual_violation),
             scalar_traits<reference>::to_double(k.complementarity)};
  if (out.kkt.primal_violation > 0) {
    const vector<reference> slack = exact.M * dU - exact.gamma;
    Eigen::Index worst = 0;
    slack.maxCoeff(&worst);
    out.worst_row = s.constraints.labels[static_cast<std::size_t>(worst)].name();
  }
  if (st == hildreth_status::budget_exhausted)
    out.warnings.push_back(fmt::format(
        "{} sweeps did not meet the stop test (last ||dlambda||^2 = {:.3g}, tolerance {:g})",
        data.max_sweeps, out.last_dlambda2, sc.problem.solver.tolerance));
  if (out.kkt.primal_violation > 0)
    out.warnings.push_back(
        fmt::format("dU violates {} by {:.3g}", out.worst_row, out.kkt.primal_violation));
  if (out.events.total() > 0)
    out.warnings.push_back(fmt::format(
        "fixed-point events: {} saturations, {} wraps, {} divisions by zero, {} invalid",
        out.events.saturations, out.events.wraps, out.events.divisions_by_zero,
        out.events.invalid));
  return out;
}

} // namespace

solve_report run_solve(const scenario& sc, const std::vector<std::string>& scalars) {
  solve_report rep;
  rep.file = sc.file;
  rep.name = sc.name;
  rep.inputs = sc.problem.model.inputs();
  rep.options = options_in_force(sc.problem);
  const qp_structure<reference> s = build_qp<reference>(sc.problem);
  const vector<reference> x = matrix_cast<reference>(sc.x);
  const vector<reference> r = matrix_cast<reference>(sc.reference);
  const vector<reference> u_prev = matrix_cast<reference>(sc.u_prev);
  const qp_instance<reference> exact = instantiate(s, x, r, u_prev);
  rep.qp = {matrix_cast<double>(exact.E),
            matrix_cast<double>(exact.F),
            matrix_cast<double>(exact.M),
            matrix_cast<double>(exact.gamma),
            {}};
  for (const auto& l : s.constraints.labels) rep.qp.row_names.push_back(l.name());
  for (const std::string& name : scalars) {
    visit_scalar(name, [&]<class T>() { rep.results.push_back(solve_in<T>(sc, s, exact)); });
  }
  return rep;
}

namespace {
nlohmann::json rows(const matrix<double>& m) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    a.push_back(row);
  }
  return a;
}
} // namespace

nlohmann::json to_json(const solve_report& r) {
  nlohmann::json qp = {{"E", rows(r.qp.E)},
                       {"F", to_std(r.qp.F)},
                       {"M", rows(r.qp.M)},
                       {"gamma", to_std(r.qp.gamma)},
                       {"row_names", r.qp.row_names}};
  nlohmann::json out = nlohmann::json::array();
  for (const solve_result& s : r.results) {
    out.push_back({{"scenario", r.name},
                   {"file", r.file},
                   {"scalar", s.scalar},
                   {"qp", qp},
                   {"dU", s.dU},
                   {"lambda", s.lambda},
                   {"sweeps", s.sweeps},
                   {"status", s.status},
                   {"converged", s.converged},
                   {"last_dlambda2", s.last_dlambda2},
                   {"tolerance_in_type", s.tolerance_in_type},
                   {"kkt",
                    {{"stationarity", s.kkt.stationarity},
                     {"primal_violation", s.kkt.primal_violation},
                     {"dual_violation", s.kkt.dual_violation},
                     {"complementarity", s.kkt.complementarity}}},
                   {"worst_row", s.worst_row},
                   {"fixed_events",
                    {{"saturations", s.events.saturations},
                     {"wraps", s.events.wraps},
                     {"divisions_by_zero", s.events.divisions_by_zero},
                     {"invalid", s.events.invalid},
                     {"checked_overflows", s.events.checked_overflows}}},
                   {"options", r.options},
                   {"warnings", s.warnings}});
  }
  return out;
}

std::string to_text(const solve_report& r) {
  std::string out = fmt::format("{} ({})\nQP: {} variables, {} constraint rows; KKT residuals of "
                                "each representation's answer on the exact QP\n\n",
                                r.name, r.file, r.qp.E.rows(), r.qp.M.rows());
  if (!r.options.empty()) {
    out += "options beyond the seed in force:\n";
    for (const auto& o : r.options) out += "  " + o + "\n";
    out += "\n";
  }
  out += fmt::format("{:<14} {:<22} {:>6} {:>11} {:>11} {:>11} {:>11} {:>11}  {}\n", "scalar",
                     "status", "sweeps", "dlambda^2", "stationar.", "primal", "dual", "compl.",
                     "du(k)");
  for (const solve_result& s : r.results) {
    std::string du; // the first move, the one applied
    for (std::size_t i = 0; i < static_cast<std::size_t>(r.inputs) && i < s.dU.size(); ++i)
      du += fmt::format("{}{:.4g}", i ? " " : "", s.dU[i]);
    out +=
        fmt::format("{:<14} {:<22} {:>6} {:>11.3g} {:>11.3g} {:>11.3g} {:>11.3g} {:>11.3g}  [{}]\n",
                    s.scalar, s.status, s.sweeps, s.last_dlambda2, s.kkt.stationarity,
                    s.kkt.primal_violation, s.kkt.dual_violation, s.kkt.complementarity, du);
  }
  bool any = false;
  for (const solve_result& s : r.results) {
    for (const std::string& w : s.warnings) {
      if (!any) out += "\nwarnings:\n";
      any = true;
      out += fmt::format("  {}: {}\n", s.scalar, w);
    }
  }
  return out;
}

} // namespace qmpc::cli
