#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/builtin_scalars.hpp>
#include <qmpc/numerics/error_metrics.hpp>
#include <qmpc/numerics/instrumented.hpp>
#include <qmpc/numerics/tolerance.hpp>
#include <qmpc/reports/check.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace qmpc::reports {
namespace {

using R = reference;

double d(const R& x) { return scalar_traits<R>::to_double(x); }

divergence divergence_of(double absolute, double range) {
  divergence dv;
  dv.absolute = absolute;
  dv.relative = range > 0 ? absolute / range : absolute;
  dv.bits = bits_of_agreement(absolute, range);
  return dv;
}

/// Everything about the scenario that every representation shares, in reference precision.
struct shared_context {
  const scenario& sc;
  qp_structure<R> qp;
  active_set_data<R> exact;
  hildreth_data<R> same_budget; ///< Hildreth in reference precision with the scenario's budget
  hildreth_data<R> one_sweep;   ///< the same, one sweep per call (for counting sweeps needed)
  vector<R> r;
  double du_scale = 0;         ///< smallest |rate limit| (the accuracy scale), or 1 without limits
  std::vector<double> u_range; ///< per input: u_max - u_min, or the reference loop's span

  explicit shared_context(const scenario& s)
      : sc(s), qp(build_qp<R>(s.problem)), exact(qp.E, qp.constraints.M),
        same_budget(make_hildreth_data<R>(qp, s.problem.solver)),
        one_sweep(make_hildreth_data<R>(qp, {1, s.problem.solver.tolerance})),
        r(matrix_cast<R>(s.reference)) {
    const auto& l = s.problem.limits;
    double smallest = std::numeric_limits<double>::infinity();
    for (const auto* b : {&l.du_min, &l.du_max})
      if (*b)
        for (Eigen::Index j = 0; j < (*b)->size(); ++j)
          if ((**b)(j) != 0) smallest = std::min(smallest, std::fabs((**b)(j)));
    du_scale = std::isfinite(smallest) ? smallest : 1.0;
  }

  [[nodiscard]] qp_instance<R> instance(const vector<R>& x, const vector<R>& u_prev) const {
    return instantiate(qp, x, r, u_prev);
  }
};

/// How far an applied move breaks the limits, in physical units and as a fraction.
struct move_violation {
  double du = 0, du_fraction = 0, u = 0, u_fraction = 0;
  std::string du_row, u_row;
};

move_violation violation_of(const constraint_limits& l, const vector<double>& u_prev,
                            const vector<double>& du) {
  move_violation v;
  const auto check = [](const std::optional<vector<double>>& lo,
                        const std::optional<vector<double>>& hi, const vector<double>& value,
                        const char* lo_name, const char* hi_name, double& amount, double& fraction,
                        std::string& row) {
    for (Eigen::Index j = 0; j < value.size(); ++j) {
      const auto consider = [&](double excess, double limit, const char* name) {
        if (excess <= amount) return;
        amount = excess;
        const double range = lo && hi ? (*hi)(j) - (*lo)(j) : 1.0;
        fraction = excess / (limit != 0 ? std::fabs(limit) : (range > 0 ? range : 1.0));
        row = fmt::format("{}[input {}]", name, j + 1);
      };
      if (lo) consider((*lo)(j)-value(j), (*lo)(j), lo_name);
      if (hi) consider(value(j) - (*hi)(j), (*hi)(j), hi_name);
    }
  };
  check(l.du_min, l.du_max, du, "du_min", "du_max", v.du, v.du_fraction, v.du_row);
  const vector<double> u = u_prev + du;
  check(l.u_min, l.u_max, u, "u_min", "u_max", v.u, v.u_fraction, v.u_row);
  return v;
}

double objective(const qp_instance<R>& qp, const vector<R>& x) {
  return d(R(R(0.5) * x.dot(qp.E * x) + x.dot(qp.F)));
}

/// Sweeps Hildreth needs in reference precision, from lambda = 0, until the applied move is
/// within `tolerance` of the exact optimum's; the cap when it never gets there.
int sweeps_needed(const shared_context& c, const vector<R>& x, const vector<R>& u_prev,
                  const vector<R>& du_star, double tolerance, int cap) {
  hildreth_workspace<R> ws(c.one_sweep);
  const Eigen::Index p = du_star.size();
  for (int sweep = 1; sweep <= cap; ++sweep) {
    const hildreth_status st = hildreth_online(c.one_sweep, ws, x, c.r, u_prev, sweep > 1);
    if (st == hildreth_status::unconstrained_optimal) return 0;
    R worst = 0;
    for (Eigen::Index j = 0; j < p; ++j) worst = std::max(worst, R(abs(ws.dU(j) - du_star(j))));
    if (d(worst) <= tolerance) return sweep;
  }
  return cap;
}

/// One representation's closed loop (or single QP), every step judged.
template <scalar T>
representation_check check_representation(const shared_context& c, int steps,
                                          const check_report& base) {
  using I = instrumented<T>;
  const scenario& sc = c.sc;
  const mpc_problem& pb = sc.problem;
  representation_check out;
  out.scalar = scalar_traits<T>::name();
  out.format_lowest = scalar_traits<T>::lowest();
  out.format_highest = scalar_traits<T>::highest();
  out.format_resolution = scalar_traits<T>::resolution();
  const tolerance_in_type tol = check_tolerance<T>(pb.solver.tolerance);
  const double tol_t = tol.value;
  out.tolerance_in_type = tol_t;
  out.warnings = tol.warnings;

  range_recorder recorder;
  const range_recording recording(recorder);
  hildreth_workspace<R> ref_ws(c.same_budget);
  std::vector<double> sweeps;
  vector<I> lambda_prev = vector<I>::Zero(c.qp.constraints.count());
  const auto on_step = [&](const loop_step<I, R>& st) {
    step_metrics m;
    m.k = st.k;
    const auto& ws = st.ctrl.workspace();
    m.status = to_string(st.result.status);
    m.sweeps = st.result.sweeps;
    m.last_dlambda2 = scalar_traits<I>::to_double(st.result.last_dlambda2);
    for (int s = 0; s < m.sweeps; ++s)
      m.dlambda2.push_back(scalar_traits<I>::to_double(ws.dlambda2(s)));
    m.events = st.events;
    const vector<R> x = augmented_state<R>(pb.model, st.xm, st.xm_prev);
    const vector<R> u_prev = matrix_cast<R>(st.u_prev);
    const qp_instance<R> qp = c.instance(x, u_prev);
    const active_set_result<R> opt = solve_active_set(c.exact, qp.F, qp.gamma, R(1e-30));
    m.degenerate_optimum = opt.degenerate();
    const vector<R> dU = matrix_cast<R>(ws.dU);
    const vector<R> lambda = matrix_cast<R>(ws.lambda);
    const kkt_residuals<R> k = kkt(qp, dU, lambda);
    m.kkt = {d(k.stationarity), d(k.primal_violation), d(k.dual_violation), d(k.complementarity)};
    m.distance_to_optimum = d(max_abs_diff(dU, opt.x));
    m.objective_gap = objective(qp, dU) - objective(qp, opt.x);
    for (Eigen::Index i = 0; i < lambda.size(); ++i) {
      if (lambda(i) > 0) ++m.active_rows;
      if (opt.lambda(i) > 0) ++m.active_rows_optimum;
    }
    // the same procedure, same budget, same QP and starting point, in reference precision
    if (pb.options.warm_start) ref_ws.lambda = matrix_cast<R>(lambda_prev);
    hildreth_online(c.same_budget, ref_ws, x, c.r, u_prev, pb.options.warm_start);
    lambda_prev = ws.lambda;
    m.divergence_dU = d(max_abs_diff(dU, ref_ws.dU));
    m.divergence_lambda = d(max_abs_diff(lambda, ref_ws.lambda));
    const int common = std::min(ws.sweeps, ref_ws.sweeps);
    for (int s = 0; s < common; ++s) {
      if (ws.active_fingerprint[static_cast<std::size_t>(s)] !=
          ref_ws.active_fingerprint[static_cast<std::size_t>(s)]) {
        m.active_set_departure = s + 1;
        break;
      }
    }
    const vector<double> u_prev_d = matrix_cast<double>(st.u_prev);
    const vector<double> du = matrix_cast<double>(st.ctrl.applied_move());
    const move_violation v = violation_of(pb.limits, u_prev_d, du);
    m.du_violation = v.du;
    m.du_violation_fraction = v.du_fraction;
    m.u_violation = v.u;
    m.u_violation_fraction = v.u_fraction;
    const Eigen::Index p = pb.model.inputs();
    const move_violation rv =
        violation_of(pb.limits, u_prev_d, matrix_cast<double>(vector<R>(ref_ws.dU.head(p))));
    m.reference_du_violation_fraction = rv.du_fraction;
    m.reference_u_violation_fraction = rv.u_fraction;
    m.y = std::vector<double>(static_cast<std::size_t>(st.y.size()));
    for (Eigen::Index i = 0; i < st.y.size(); ++i) m.y[static_cast<std::size_t>(i)] = d(st.y(i));
    const vector<double> u = matrix_cast<double>(st.ctrl.applied_input());
    m.u.assign(u.data(), u.data() + u.size());
    m.du.assign(du.data(), du.data() + du.size());
    for (const double value : m.u)
      if (!std::isfinite(value)) out.non_finite = true;
    // summaries
    ++out.steps;
    if (st.result.status == hildreth_status::budget_exhausted) ++out.budget_hits;
    sweeps.push_back(m.sweeps);
    out.worst_kkt.stationarity = std::max(out.worst_kkt.stationarity, m.kkt.stationarity);
    out.worst_kkt.primal_violation =
        std::max(out.worst_kkt.primal_violation, m.kkt.primal_violation);
    out.worst_kkt.dual_violation = std::max(out.worst_kkt.dual_violation, m.kkt.dual_violation);
    out.worst_kkt.complementarity = std::max(out.worst_kkt.complementarity, m.kkt.complementarity);
    out.worst_distance_to_optimum = std::max(out.worst_distance_to_optimum, m.distance_to_optimum);
    out.worst_objective_gap = std::max(out.worst_objective_gap, m.objective_gap);
    if (v.du > out.worst_du.amount) out.worst_du = {v.du, v.du_fraction, v.du_row, st.k};
    if (v.u > out.worst_u.amount) out.worst_u = {v.u, v.u_fraction, v.u_row, st.k};
    out.worst_divergence_dU = std::max(out.worst_divergence_dU, m.divergence_dU);
    out.worst_divergence_lambda = std::max(out.worst_divergence_lambda, m.divergence_lambda);
    if (m.active_set_departure > 0 && out.first_departure_step < 0) {
      out.first_departure_step = st.k;
      out.first_active_set_departure = m.active_set_departure;
    }
    out.events += m.events;
    out.per_step.push_back(std::move(m));
  };
  closed_loop_setup setup = closed_loop_from(sc, steps);
  run_closed_loop<I, R>(pb, setup, on_step);
  out.sweeps = percentiles_of(sweeps);

  // closed loop against the reference loop
  double dy = 0;
  double du_loop = 0;
  double y_span = 0;
  for (std::size_t k = 0; k < out.per_step.size() && k < base.reference_y.size(); ++k) {
    for (std::size_t i = 0; i < out.per_step[k].y.size(); ++i) {
      dy = std::max(dy, std::fabs(out.per_step[k].y[i] - base.reference_y[k][i]));
      y_span = std::max(y_span, std::fabs(base.reference_y[k][i] - base.reference_y[0][i]));
    }
    for (std::size_t i = 0; i < out.per_step[k].u.size(); ++i)
      du_loop = std::max(du_loop, std::fabs(out.per_step[k].u[i] - base.reference_u[k][i]));
  }
  double u_range = std::numeric_limits<double>::infinity();
  for (const double r : c.u_range) u_range = std::min(u_range, r);
  out.loop_y = divergence_of(dy, y_span > 0 ? y_span : 1.0);
  out.loop_u = divergence_of(du_loop, std::isfinite(u_range) ? u_range : 1.0);

  // ranges against the format
  for (const quantity_range& q : recorder.ranges()) {
    range_entry e{q, std::numeric_limits<double>::infinity()};
    const double mag = std::max(std::fabs(q.min), std::fabs(q.max));
    const double limit =
        std::min(std::fabs(scalar_traits<T>::lowest()), scalar_traits<T>::highest());
    if (std::isfinite(limit) && mag > 0) e.headroom_bits = std::log2(limit) - std::log2(mag);
    out.ranges.push_back(e);
  }

  // verdict
  const verdict_thresholds& th = base.thresholds;
  bool extra_violation = false;
  for (const step_metrics& m : out.per_step)
    if (m.du_violation_fraction - m.reference_du_violation_fraction > th.fail_extra_violation ||
        m.u_violation_fraction - m.reference_u_violation_fraction > th.fail_extra_violation)
      extra_violation = true;
  std::vector<std::string> fail;
  std::vector<std::string> warn;
  if (out.non_finite) fail.emplace_back("non-finite applied input");
  if (out.events.wraps > 0) fail.push_back(fmt::format("{} fixed-point wraps", out.events.wraps));
  if (out.loop_u.relative > th.fail_divergence)
    fail.push_back(fmt::format("applied u departs from the reference loop by {:.3g} ({:.2g}% of "
                               "the u range, threshold {:g}%)",
                               out.loop_u.absolute, 100 * out.loop_u.relative,
                               100 * th.fail_divergence));
  if (extra_violation)
    fail.push_back(fmt::format("an applied move breaks a limit by more than {:g}% of it beyond "
                               "what the same 40 sweeps do in reference precision",
                               100 * th.fail_extra_violation));
  if (out.budget_hits > 0)
    warn.push_back(fmt::format("{} sweeps hit the budget on {} of {} steps", base.max_sweeps,
                               out.budget_hits, out.steps));
  if (out.worst_du.fraction > th.warn_violation)
    warn.push_back(fmt::format(
        "the applied move exceeds {} by {:.3g} ({:.2f}x the limit) at step {}", out.worst_du.row,
        out.worst_du.amount, out.worst_du.fraction, out.worst_du.step));
  if (out.worst_u.fraction > th.warn_violation)
    warn.push_back(
        fmt::format("the applied input exceeds {} by {:.3g} ({:.2f}x the limit) at step {}",
                    out.worst_u.row, out.worst_u.amount, out.worst_u.fraction, out.worst_u.step));
  if (out.events.saturations + out.events.divisions_by_zero + out.events.checked_overflows > 0)
    warn.push_back(fmt::format("{} saturations and {} divisions by zero", out.events.saturations,
                               out.events.divisions_by_zero));
  if (out.loop_u.relative > th.warn_divergence && out.loop_u.relative <= th.fail_divergence)
    warn.push_back(
        fmt::format("applied u departs from the reference loop by {:.2g}% of the u range",
                    100 * out.loop_u.relative));
  if (tol_t == 0.0) warn.emplace_back("the stop test can never pass in this format");
  out.verdict = !fail.empty() ? "fail" : (!warn.empty() ? "warn" : "pass");
  out.reasons = !fail.empty() ? fail : warn;
  if (!fail.empty()) out.reasons.insert(out.reasons.end(), warn.begin(), warn.end());
  return out;
}

} // namespace

percentiles percentiles_of(std::vector<double> v) {
  percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())) - 1);
    return v[std::min(i, v.size() - 1)];
  };
  p.p50 = at(0.50);
  p.p90 = at(0.90);
  p.p99 = at(0.99);
  p.max = v.back();
  return p;
}

check_report run_check(const scenario& sc, const check_settings& settings) {
  check_report rep;
  rep.file = sc.file;
  rep.name = sc.name;
  rep.settings = settings;
  rep.steps = settings.steps < 0 ? sc.steps : settings.steps;
  rep.max_sweeps = sc.problem.solver.max_sweeps;
  rep.tolerance = sc.problem.solver.tolerance;
  rep.options = options_in_force(sc.problem);
  for (const auto& s : settings.scalars) (void)parse_scalar_name(s);
  shared_context c(sc);

  // the reference loop: controller and plant in reference precision
  const int loop_steps = std::max(rep.steps, 1);
  std::vector<double> needed;
  std::vector<double> u_lo, u_hi;
  const auto on_step = [&](const loop_step<R, R>& st) {
    std::vector<double> y(static_cast<std::size_t>(st.y.size()));
    for (Eigen::Index i = 0; i < st.y.size(); ++i) y[static_cast<std::size_t>(i)] = d(st.y(i));
    rep.reference_y.push_back(y);
    const vector<double> u = matrix_cast<double>(st.ctrl.applied_input());
    rep.reference_u.emplace_back(u.data(), u.data() + u.size());
    if (u_lo.empty()) {
      u_lo.assign(u.data(), u.data() + u.size());
      u_hi = u_lo;
    }
    for (std::size_t j = 0; j < u_lo.size(); ++j) {
      u_lo[j] = std::min(u_lo[j], u(static_cast<Eigen::Index>(j)));
      u_hi[j] = std::max(u_hi[j], u(static_cast<Eigen::Index>(j)));
    }
    if (st.result.status == hildreth_status::unconstrained_optimal) return;
    ++rep.constrained_steps;
    const vector<R> x = augmented_state<R>(sc.problem.model, st.xm, st.xm_prev);
    const qp_instance<R> qp = c.instance(x, st.u_prev);
    const active_set_result<R> opt = solve_active_set(c.exact, qp.F, qp.gamma, R(1e-30));
    if (opt.degenerate()) ++rep.degenerate_steps;
    const kkt_residuals<R> cert = kkt(qp, opt.x, opt.lambda);
    for (const R* v :
         {&cert.stationarity, &cert.primal_violation, &cert.dual_violation, &cert.complementarity})
      rep.reference_kkt_worst = std::max(rep.reference_kkt_worst, d(*v));
    const vector<R> du_star = opt.x.head(sc.problem.model.inputs());
    const int n =
        sweeps_needed(c, x, st.u_prev, du_star, settings.accuracy * c.du_scale, settings.sweep_cap);
    if (n >= settings.sweep_cap) ++rep.sweeps_needed_capped;
    needed.push_back(n);
  };
  run_closed_loop<R, R>(sc.problem, closed_loop_from(sc, loop_steps), on_step);
  rep.sweeps_needed = percentiles_of(needed);
  const auto& l = sc.problem.limits;
  for (Eigen::Index j = 0; j < sc.problem.model.inputs(); ++j) {
    const auto uj = static_cast<std::size_t>(j);
    const double span = (l.u_min && l.u_max) ? (*l.u_max)(j) - (*l.u_min)(j)
                                             : (u_hi.empty() ? 1.0 : u_hi[uj] - u_lo[uj]);
    c.u_range.push_back(span > 0 ? span : 1.0);
  }

  for (const std::string& name : settings.scalars) {
    visit_scalar(name, [&]<class T>() {
      rep.representations.push_back(check_representation<T>(c, loop_steps, rep));
    });
  }
  return rep;
}

} // namespace qmpc::reports
