// The check: the reference loop in 50 digits, then each representation's closed loop traced by
// its runner and every step judged on the exact QP. Nothing here depends on the scalar type.

#include "engine_util.hpp"
#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/error_metrics.hpp>

#include <qmpc/verify/cancel.hpp>
#include <qmpc/verify/check.hpp>
#include <qmpc/verify/fingerprint.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace qmpc::verify {
namespace {

using detail::d;
using detail::to_std;

divergence divergence_of(double absolute, double range) {
  divergence dv;
  dv.absolute = absolute;
  dv.relative = range > 0 ? absolute / range : absolute;
  dv.bits = bits_of_agreement(absolute, range);
  return dv;
}

} // namespace

// Not in the anonymous namespace: check_session::shared derives from it.
namespace detail {
/// Everything about the scenario that every representation shares, in reference precision.
struct shared_context {
  const scenario& sc;
  controller_offline offline;                  ///< what every representation's data is rounded from
  std::optional<controller_offline> perturbed; ///< the same with check_settings::perturb
  const qp_structure<R>& qp;
  active_set_data<R> exact;
  hildreth_data<R> same_budget; ///< Hildreth in reference precision with the scenario's budget
  std::vector<int> shift_from = warm_start_shift(offline.qp.constraints.labels);
  vector<R> r;
  double du_scale = 0;         ///< smallest |rate limit| (the accuracy scale), or 1 without limits
  std::vector<double> u_range; ///< per input: u_max - u_min, or the reference loop's span

  explicit shared_context(const scenario& s)
      : sc(s), offline(prepare_controller(s.problem)), qp(offline.qp),
        exact(qp.E, qp.constraints.M),
        same_budget(make_hildreth_data<R>(offline.solver, s.problem.solver)),
        r(matrix_cast<R>(s.reference)) {
    const auto& l = s.problem.limits;
    double smallest = std::numeric_limits<double>::infinity();
    for (const auto* b : {&l.du_min, &l.du_max})
      if (*b)
        for (Eigen::Index j = 0; j < (*b)->size(); ++j)
          if ((**b)(j) != 0) smallest = std::min(smallest, std::fabs((**b)(j)));
    du_scale = std::isfinite(smallest) ? smallest : 1.0;
  }

  /// A QP of the scenario whose E and M are set; `refresh` gives it a state's F and gamma.
  [[nodiscard]] qp_instance<R> instance_shape() const { return {qp.E, {}, qp.constraints.M, {}}; }
  /// The QP of state x, in `out` from `instance_shape` (E and M are not copied again).
  void refresh(qp_instance<R>& out, const vector<R>& x, const vector<R>& u_prev) const {
    refresh_instance(out, qp, x, r, u_prev);
  }
};
} // namespace detail
using detail::shared_context;

namespace {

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
        if (!is_worse(excess, amount)) return;
        amount = max_keeping_nan(amount, excess);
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

/// The reference step (same procedure in 50 digits) with the per-sweep active sets.
struct reference_trace {
  std::vector<std::uint64_t> fingerprints;
  template <class T>
  void value(quantity, const T&) {}
  void sweep_done(int, const R* lambda, int m, const R&) {
    fnv1a h;
    for (int i = 0; i < m; ++i)
      if (R(0) < lambda[i]) h.add(static_cast<std::uint64_t>(i + 1));
    fingerprints.push_back(h.value());
  }
};

/// Watches the sweeps of one reference step and ends them at the first sweep whose applied
/// move (the first p entries of dU = x_unc - E^-1 M' lambda, computed as the step computes them)
/// is within `tolerance` of the exact optimum's. With polish, the move is the one a step ending
/// at that sweep applies: from the polished lambda when the polish finds a KKT point (watched
/// over the first polish_watch_sweeps sweeps; later sweeps count without it).
class move_watch {
public:
  static constexpr int polish_watch_sweeps = 2000;
  move_watch(const hildreth_view<R>& v, const vector<R>& du_star, double tolerance)
      : v_(v), du_star_(du_star), tolerance_(tolerance),
        x_unc_(static_cast<std::size_t>(v.dims.nu)) {
    if (v.polish_rounds > 0) {
      const auto m = static_cast<std::size_t>(v.dims.m);
      K_.resize(m);
      lambda_.resize(m);
      work_.resize(static_cast<std::size_t>(polish_work_size(v.dims)));
      rows_.resize(static_cast<std::size_t>(polish_rows_size(v.dims)));
      sums_.resize(m);
    }
  }
  void value(quantity q, const R& value) {
    if (q == quantity::x_unc && seen_ < x_unc_.size()) x_unc_[seen_++] = value;
    if (q == quantity::K && seen_K_ < K_.size()) K_[seen_K_++] = value;
  }
  template <class T>
  void value(quantity, const T&) {}
  void sweep_done(int sweep, const R* lambda, int m, const R&) {
    if (sweep % 256 == 0) throw_if_cancelled();
    if (v_.polish_rounds > 0 && sweep <= polish_watch_sweeps) {
      std::copy(lambda, lambda + m, lambda_.begin());
      const hildreth_buffers<R> b{x_unc_.data(), K_.data(),    lambda_.data(), nullptr,
                                  nullptr,       work_.data(), rows_.data(),   sums_.data()};
      no_trace none;
      if (hildreth_polish(v_, b, none)) lambda = lambda_.data();
    }
    R worst = 0;
    for (std::size_t j = 0; j < static_cast<std::size_t>(du_star_.size()); ++j) {
      const R du = x_unc_[j] - dot(v_.EinvMt + static_cast<std::ptrdiff_t>(j) * m, lambda, m);
      worst = max_keeping_nan(worst, R(abs(du - du_star_(static_cast<Eigen::Index>(j)))));
    }
    if (d(worst) <= tolerance_) reached_ = sweep;
  }
  [[nodiscard]] bool stop_requested() const { return reached_ > 0; }
  [[nodiscard]] int reached() const { return reached_; }

private:
  const hildreth_view<R>& v_;
  const vector<R>& du_star_;
  double tolerance_;
  std::vector<R> x_unc_;
  std::size_t seen_ = 0;
  std::vector<R> K_, lambda_, work_; // polish: K as the step computed it, and the polish's own
  std::vector<int> rows_;
  std::vector<scalar_traits<R>::accumulator> sums_;
  std::size_t seen_K_ = 0;
  int reached_ = 0;
};

/// Sweeps Hildreth needs in reference precision, from lambda = 0, until the applied move is
/// within `tolerance` of the exact optimum's; the cap when it never gets there. One call runs
/// the sweeps (the stop test off: only the move counts), the watch ends them.
int sweeps_needed(const shared_context& c, const vector<R>& x, const vector<R>& u_prev,
                  const vector<R>& du_star, double tolerance, int cap) {
  hildreth_workspace<R> ws(c.same_budget.dims);
  hildreth_view<R> v = c.same_budget.view(); // the scenario's method, remedies included
  v.max_sweeps = cap;
  v.tolerance = R(0); // ||dlambda||^2 < 0 never holds
  v.stop = stop_rule::dlambda;
  move_watch watch(v, du_star, tolerance);
  const auto st = hildreth_step(v, ws.buffers(), x.data(), c.r.data(), u_prev.data(), false, watch);
  if (st.status == hildreth_status::unconstrained_optimal) return 0;
  return watch.reached() > 0 ? watch.reached() : cap;
}

/// A plant state of the loop, as the judge sees it.
struct plant_point {
  int k;
  const vector<R>& xm;
  const vector<R>& xm_prev;
  const vector<R>& y;
};

/// One step of a representation judged against the exact optimum and the same-budget
/// reference on the same QP.
class step_judge {
public:
  explicit step_judge(const shared_context& c)
      : c_(c), qp_(c.instance_shape()), ref_ws_(c.same_budget.dims),
        lambda_prev_(vector<R>::Zero(c.same_budget.dims.m)) {}

  step_metrics operator()(const plant_point& pt, const step_record& rec) {
    const mpc_problem& pb = c_.sc.problem;
    step_metrics m;
    m.k = pt.k;
    m.status = rec.status;
    m.sweeps = rec.sweeps;
    m.polished = rec.polished;
    m.last_dlambda2 = rec.last_dlambda2;
    m.dlambda2 = rec.dlambda2;
    m.events = rec.events;
    const vector<R> x = augmented_state<R>(pb.model, pt.xm, pt.xm_prev);
    c_.refresh(qp_, x, rec.u_prev);
    const qp_instance<R>& qp = qp_;
    const active_set_result<R> opt = solve_active_set(c_.exact, qp.F, qp.gamma, R(1e-30));
    m.degenerate_optimum = opt.degenerate();
    const kkt_residuals<R> k = kkt(qp, rec.dU, rec.lambda);
    m.kkt = detail::in_double(k);
    m.distance_to_optimum = d(max_abs_diff(rec.dU, opt.x));
    const Eigen::Index p = pb.model.inputs();
    m.move_error =
        d(max_abs_diff(vector<R>(rec.dU.head(p)), vector<R>(opt.x.head(p)))) / c_.du_scale;
    m.objective_gap = objective(qp, rec.dU) - objective(qp, opt.x);
    for (Eigen::Index i = 0; i < rec.lambda.size(); ++i) {
      if (rec.lambda(i) > 0) ++m.active_rows;
      if (opt.lambda(i) > 0) ++m.active_rows_optimum;
    }
    // the same procedure, same budget, same QP and starting point, in reference precision
    const bool warm = pb.options.warm_start;
    if (warm) {
      ref_ws_.lambda = lambda_prev_;
      if (pb.options.shift_warm_start) // as controller_step shifts it
        for (Eigen::Index i = 0; i < ref_ws_.lambda.size(); ++i) {
          const int from = c_.shift_from[static_cast<std::size_t>(i)];
          ref_ws_.lambda(i) = from >= 0 ? lambda_prev_(from) : R(0);
        }
    }
    reference_trace trace;
    hildreth_online(c_.same_budget, ref_ws_, x, c_.r, rec.u_prev, warm, trace);
    lambda_prev_ = rec.lambda;
    const vector<R>& ref_dU = ref_ws_.dU;
    m.divergence_dU = d(max_abs_diff(rec.dU, ref_dU));
    m.divergence_lambda = d(max_abs_diff(rec.lambda, ref_ws_.lambda));
    const std::size_t common = std::min(rec.active_fingerprint.size(), trace.fingerprints.size());
    for (std::size_t s = 0; s < common; ++s) {
      if (rec.active_fingerprint[s] != trace.fingerprints[s]) {
        m.active_set_departure = static_cast<int>(s) + 1;
        break;
      }
    }
    const vector<double> u_prev_d = matrix_cast<double>(rec.u_prev);
    const vector<double> du = matrix_cast<double>(rec.du);
    const move_violation v = violation_of(pb.limits, u_prev_d, du);
    m.du_violation = v.du;
    m.du_violation_fraction = v.du_fraction;
    m.u_violation = v.u;
    m.u_violation_fraction = v.u_fraction;
    du_row = v.du_row;
    u_row = v.u_row;
    const move_violation rv =
        violation_of(pb.limits, u_prev_d, matrix_cast<double>(vector<R>(ref_dU.head(p))));
    m.reference_du_violation_fraction = rv.du_fraction;
    m.reference_u_violation_fraction = rv.u_fraction;
    m.y = to_std(pt.y);
    m.u = to_std(rec.u);
    m.du = to_std(rec.du);
    return m;
  }

  std::string du_row, u_row; ///< the rows the last step's worst violations were on

private:
  const shared_context& c_;
  qp_instance<R> qp_;
  hildreth_workspace<R> ref_ws_;
  vector<R> lambda_prev_;
};

/// Adds one judged step to the representation's summary.
void accumulate(representation_check& out, step_metrics m, const step_judge& judge,
                const verdict_thresholds& th, std::vector<double>& sweeps) {
  for (const double value : m.u)
    if (!std::isfinite(value)) out.non_finite = true;
  ++out.steps;
  if (m.status == hildreth_status::budget_exhausted) ++out.budget_hits;
  if (m.polished) ++out.polished_steps;
  sweeps.push_back(m.sweeps);
  out.worst_kkt.stationarity = max_keeping_nan(out.worst_kkt.stationarity, m.kkt.stationarity);
  out.worst_kkt.primal_violation =
      max_keeping_nan(out.worst_kkt.primal_violation, m.kkt.primal_violation);
  out.worst_kkt.dual_violation =
      max_keeping_nan(out.worst_kkt.dual_violation, m.kkt.dual_violation);
  out.worst_kkt.complementarity =
      max_keeping_nan(out.worst_kkt.complementarity, m.kkt.complementarity);
  out.worst_distance_to_optimum =
      max_keeping_nan(out.worst_distance_to_optimum, m.distance_to_optimum);
  out.worst_move_error = max_keeping_nan(out.worst_move_error, m.move_error);
  out.worst_objective_gap = max_keeping_nan(out.worst_objective_gap, m.objective_gap);
  if (is_worse(m.du_violation, out.worst_du.amount))
    out.worst_du = {m.du_violation, m.du_violation_fraction, judge.du_row, m.k};
  if (is_worse(m.u_violation, out.worst_u.amount))
    out.worst_u = {m.u_violation, m.u_violation_fraction, judge.u_row, m.k};
  out.worst_divergence_dU = max_keeping_nan(out.worst_divergence_dU, m.divergence_dU);
  out.worst_divergence_lambda = max_keeping_nan(out.worst_divergence_lambda, m.divergence_lambda);
  if (m.active_set_departure > 0 && out.first_departure_step < 0) {
    out.first_departure_step = m.k;
    out.first_active_set_departure = m.active_set_departure;
  }
  if (m.du_violation_fraction - m.reference_du_violation_fraction > th.fail_extra_violation ||
      m.u_violation_fraction - m.reference_u_violation_fraction > th.fail_extra_violation)
    out.extra_violation = true;
  out.events += m.events;
  out.per_step.push_back(std::move(m));
}

/// The closed loop against the reference loop.
void compare_loops(representation_check& out, const check_report& base, const shared_context& c) {
  double dy = 0;
  double du_loop = 0;
  double y_span = 0;
  std::vector<double> y_steps, u_steps; // each step's worst divergence
  for (std::size_t k = 0; k < out.per_step.size() && k < base.reference_y.size(); ++k) {
    double y_k = 0;
    double u_k = 0;
    for (std::size_t i = 0; i < out.per_step[k].y.size(); ++i) {
      y_k = max_keeping_nan(y_k, std::fabs(out.per_step[k].y[i] - base.reference_y[k][i]));
      y_span = std::max(y_span, std::fabs(base.reference_y[k][i] - base.reference_y[0][i]));
    }
    for (std::size_t i = 0; i < out.per_step[k].u.size(); ++i)
      u_k = max_keeping_nan(u_k, std::fabs(out.per_step[k].u[i] - base.reference_u[k][i]));
    // a step that is not finite is the worst one
    dy = max_keeping_nan(dy, y_k);
    du_loop = max_keeping_nan(du_loop, u_k);
    y_steps.push_back(std::isnan(y_k) ? std::numeric_limits<double>::infinity() : y_k);
    u_steps.push_back(std::isnan(u_k) ? std::numeric_limits<double>::infinity() : u_k);
  }
  double u_range = std::numeric_limits<double>::infinity();
  for (const double r : c.u_range) u_range = std::min(u_range, r);
  const double y_scale = y_span > 0 ? y_span : 1.0;
  const double u_scale = std::isfinite(u_range) ? u_range : 1.0;
  out.loop_y = divergence_of(dy, y_scale);
  out.loop_u = divergence_of(du_loop, u_scale);
  out.loop_y.p99_relative = percentiles_of(y_steps).p99 / y_scale;
  out.loop_u.p99_relative = percentiles_of(u_steps).p99 / u_scale;
}

/// The measured ranges against the format's.
void ranges_against_format(representation_check& out, const controller_runner& runner) {
  const representation_info& info = runner.info();
  const double limit = std::min(std::fabs(info.lowest), info.highest);
  for (const quantity_range& q : runner.ranges()) {
    range_entry e{q, std::numeric_limits<double>::infinity()};
    const double mag = std::max(std::fabs(q.min), std::fabs(q.max));
    if (std::isfinite(limit) && mag > 0) e.headroom_bits = std::log2(limit) - std::log2(mag);
    out.ranges.push_back(e);
  }
}

/// A format that cannot hold the offline data: a fail verdict with the reason.
representation_check unfit_representation(const scalar_spec& spec, const format_range_error& e,
                                          int max_sweeps, const verdict_thresholds& th) {
  representation_check out;
  out.scalar = spec.canonical_name();
  out.format_lowest = e.lowest();
  out.format_highest = e.highest();
  out.unfit = unfit_from(e, spec);
  out.findings = judge(out, max_sweeps, th);
  out.result = verdict_of(out.findings);
  return out;
}

/// The offline matrices by the names check_settings::perturb uses (core/hildreth.hpp).
std::vector<std::pair<std::string, matrix<R>*>> named_offline(hildreth_matrices& h) {
  return {{"Kx", &h.Kx},
          {"Kr", &h.Kr},
          {"M", &h.M},
          {"g0", &h.g0},
          {"Gu", &h.Gu},
          {"Gx", &h.Gx},
          {"Tdual", &h.Tdual},
          {"EinvMt", &h.EinvMt},
          {"neg_diag", &h.neg_diag},
          {"inv_diag", &h.inv_diag}};
}

/// One representation's closed loop (or single QP), every step judged.
representation_check check_representation(const shared_context& c, const std::string& name,
                                          int steps, const check_report& base) {
  const mpc_problem& pb = c.sc.problem;
  const scalar_spec spec = parse_scalar_name(name);
  std::unique_ptr<controller_runner> runner;
  try {
    runner = make_runner(spec, c.perturbed ? *c.perturbed : c.offline);
  } catch (const format_range_error& e) {
    return unfit_representation(spec, e, base.max_sweeps, base.thresholds);
  }
  const representation_info& info = runner->info();
  representation_check out;
  out.scalar = info.name;
  out.format_lowest = info.lowest;
  out.format_highest = info.highest;
  out.format_resolution = info.resolution;
  out.tolerance_in_type = info.tolerance_in_type;
  out.warnings = tolerance_warnings(info, pb.solver);

  const closed_loop_setup setup = closed_loop_from(c.sc, steps);
  runner->start(matrix_cast<R>(setup.xm_prev), matrix_cast<R>(setup.u_prev), c.r);
  step_judge judge_step(c);
  std::vector<double> sweeps;
  step_record rec;
  run_plant_loop<R>(
      pb, setup, [&](int k, const vector<R>& xm, const vector<R>& xm_prev, const vector<R>& y) {
        throw_if_cancelled();
        runner->step(xm, rec);
        accumulate(out, judge_step({k, xm, xm_prev, y}, rec), judge_step, base.thresholds, sweeps);
        return rec.u;
      });
  out.sweeps = percentiles_of(sweeps);
  compare_loops(out, base, c);
  ranges_against_format(out, *runner);
  out.findings = judge(out, base.max_sweeps, base.thresholds);
  out.result = verdict_of(out.findings);
  return out;
}

/// The reference loop: controller and plant in reference precision; the exact optimum of each
/// constrained step and the sweeps Hildreth needs there.
void run_reference_loop(check_report& rep, shared_context& c, int steps) {
  const scenario& sc = c.sc;
  std::unique_ptr<controller_runner> runner =
      make_runner(parse_scalar_name("mp50"), c.offline, {false, false});
  std::vector<double> needed;
  std::vector<double> u_lo, u_hi;
  const closed_loop_setup setup = closed_loop_from(sc, steps);
  runner->start(matrix_cast<R>(setup.xm_prev), matrix_cast<R>(setup.u_prev), c.r);
  step_record rec;
  qp_instance<R> qp = c.instance_shape();
  run_plant_loop<R>(
      sc.problem, setup,
      [&](int, const vector<R>& xm, const vector<R>& xm_prev, const vector<R>& y) {
        throw_if_cancelled();
        runner->step(xm, rec);
        rep.reference_y.push_back(to_std(y));
        const std::vector<double> u = to_std(rec.u);
        rep.reference_u.push_back(u);
        if (u_lo.empty()) {
          u_lo = u;
          u_hi = u;
        }
        for (std::size_t j = 0; j < u_lo.size(); ++j) {
          u_lo[j] = std::min(u_lo[j], u[j]);
          u_hi[j] = std::max(u_hi[j], u[j]);
        }
        if (rec.status != hildreth_status::unconstrained_optimal) {
          ++rep.constrained_steps;
          const vector<R> x = augmented_state<R>(sc.problem.model, xm, xm_prev);
          c.refresh(qp, x, rec.u_prev);
          const active_set_result<R> opt = solve_active_set(c.exact, qp.F, qp.gamma, R(1e-30));
          if (opt.degenerate()) ++rep.degenerate_steps;
          if (opt.status == active_set_status::infeasible) ++rep.infeasible_steps;
          const kkt_residuals<R> cert = kkt(qp, opt.x, opt.lambda);
          for (const R* v : {&cert.stationarity, &cert.primal_violation, &cert.dual_violation,
                             &cert.complementarity})
            rep.reference_kkt_worst = max_keeping_nan(rep.reference_kkt_worst, d(*v));
          const vector<R> du_star = opt.x.head(sc.problem.model.inputs());
          const int n = sweeps_needed(c, x, rec.u_prev, du_star, rep.settings.accuracy * c.du_scale,
                                      rep.settings.sweep_cap);
          if (n >= rep.settings.sweep_cap) ++rep.sweeps_needed_capped;
          needed.push_back(n);
        }
        return rec.u;
      });
  rep.sweeps_needed = percentiles_of(needed);
  const auto& l = sc.problem.limits;
  for (Eigen::Index j = 0; j < sc.problem.model.inputs(); ++j) {
    const auto uj = static_cast<std::size_t>(j);
    const double span = (l.u_min && l.u_max) ? (*l.u_max)(j) - (*l.u_min)(j)
                                             : (u_hi.empty() ? 1.0 : u_hi[uj] - u_lo[uj]);
    c.u_range.push_back(span > 0 ? span : 1.0);
  }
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

std::vector<std::string> tolerance_warnings(const representation_info& info,
                                            const solver_settings& solver) {
  std::vector<std::string> w;
  // the stop test in force: ||dlambda||^2 < tolerance (the seed's), or every row's KKT residual
  // below kkt_tolerance
  const bool kkt = solver.stop == stop_rule::kkt;
  const double tolerance = kkt ? solver.kkt_tolerance : solver.tolerance;
  const double in_type = kkt ? info.kkt_tolerance_in_type : info.tolerance_in_type;
  const char* const name = kkt ? "kkt_tolerance" : "tolerance";
  const char* const test =
      kkt ? "every row's KKT residual < kkt_tolerance" : "||dlambda||^2 < tolerance";
  if (in_type == 0.0) {
    w.push_back(fmt::format("{} {:g} rounds to 0 in {} (resolution {:g}): the stop test {} can "
                            "never pass, every constrained step runs the whole budget",
                            name, tolerance, info.name, info.resolution, test));
  } else if (std::fabs(in_type - tolerance) > 0.01 * tolerance) {
    w.push_back(
        fmt::format("{} {:g} is represented as {:g} in {}", name, tolerance, in_type, info.name));
  }
  return w;
}

struct check_session::shared : shared_context {
  using shared_context::shared_context;
};

check_session::check_session(const scenario& sc, const check_settings& settings) {
  base_.file = sc.file;
  base_.name = sc.name;
  base_.settings = settings;
  base_.steps = settings.steps < 0 ? sc.steps : settings.steps;
  base_.max_sweeps = sc.problem.solver.max_sweeps;
  base_.tolerance = sc.problem.solver.tolerance;
  base_.options = options_in_force(sc.problem);
  shared_ = std::make_unique<shared>(sc);
  if (settings.perturb) {
    const offline_perturbation& p = *settings.perturb;
    controller_offline off = shared_->offline;
    matrix<R>* target = nullptr;
    for (const auto& [name, m] : named_offline(off.solver))
      if (name == p.matrix) target = m;
    if (target == nullptr) {
      std::string all;
      for (const auto& n : offline_matrix_names()) all += (all.empty() ? "" : ", ") + n;
      throw setup_error("perturb.matrix",
                        "expected one of " + all + ", found '" + printable(p.matrix) + "'");
    }
    if (p.row < 1 || p.col < 1 || p.row > target->rows() || p.col > target->cols())
      throw setup_error("perturb",
                        fmt::format("expected an entry of {} ({} x {}), found ({}, {})", p.matrix,
                                    target->rows(), target->cols(), p.row, p.col));
    (*target)(p.row - 1, p.col - 1) *= R(p.factor);
    shared_->perturbed = std::move(off);
    base_.options.push_back(fmt::format(
        "offline data perturbed: {}({}, {}) multiplied by {} in every representation, not in the "
        "50-digit reference",
        p.matrix, p.row, p.col, p.factor));
  }
  run_reference_loop(base_, *shared_, std::max(base_.steps, 1));
}

const std::vector<std::string>& offline_matrix_names() {
  static const std::vector<std::string> names = [] {
    hildreth_matrices none;
    std::vector<std::string> out;
    for (const auto& entry : named_offline(none)) out.push_back(entry.first);
    return out;
  }();
  return names;
}

check_session::~check_session() = default;

representation_check check_session::check(const std::string& scalar) const {
  return check_representation(*shared_, scalar, std::max(base_.steps, 1), base_);
}

const controller_offline& check_session::offline() const { return shared_->offline; }

check_report check_session::report(std::vector<representation_check> representations) const {
  check_report rep = base_;
  rep.representations = std::move(representations);
  return rep;
}

check_report run_check(const scenario& sc, const check_settings& settings, int threads,
                       const std::function<void(std::size_t, std::size_t)>& progress) {
  for (const auto& s : settings.scalars) (void)parse_scalar_name(s);
  const std::size_t total = settings.scalars.size() + 1;
  const check_session session(sc, settings);
  if (progress) progress(1, total);
  std::vector<representation_check> reps(settings.scalars.size());
  parallel_for(
      reps.size(), threads, [&](std::size_t i) { reps[i] = session.check(settings.scalars[i]); },
      [&](std::size_t done, std::size_t) {
        if (progress) progress(done + 1, total);
      });
  return session.report(std::move(reps));
}

} // namespace qmpc::verify
