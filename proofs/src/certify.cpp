// qmpc certify: the data from the core (the exact QP and the controller's own rounded data),
// the bounds from the checker's derivation, and the evidence around them: a sampled run of the
// step over the envelope, the closed loop judged a posteriori, the splits of the word.
#include <qmpc/proofs/certify.hpp>

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <sstream>

namespace qmpc::proofs {
namespace {

rmatrix exact_matrix(const matrix<reference>& a) {
  rmatrix out(static_cast<int>(a.rows()), static_cast<int>(a.cols()));
  for (int i = 0; i < out.rows; ++i)
    for (int j = 0; j < out.cols; ++j) out(i, j) = rational(a(i, j)); // an exact binary fraction
  return out;
}

rmatrix rounded_matrix(const std::vector<qvalue>& v, int rows, int cols, const qformat_exact& f) {
  rmatrix out(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      out(i, j) = f.value(integer(v[static_cast<std::size_t>(i * cols + j)].raw()));
  return out;
}

qformat_exact exact_format_of(const qformat& f) {
  qformat_exact e;
  e.integer_bits = f.integer_bits;
  e.fraction_bits = f.fraction_bits;
  e.rnd = f.rounding == rounding_mode::floor  ? rounding::floor
          : f.rounding == rounding_mode::even ? rounding::even
                                              : rounding::nearest;
  e.ovf = f.overflow == overflow_mode::wrap      ? overflow::wrap
          : f.overflow == overflow_mode::checked ? overflow::checked
                                                 : overflow::saturate;
  return e;
}

// The box [lo, hi] of doubles rounded outward onto the format's grid, widened by `widen` LSBs.
std::vector<interval> outward(const scenario_box& b, const qformat_exact& f, int widen) {
  std::vector<interval> out;
  const rational s = pow2(f.fraction_bits);
  for (Eigen::Index i = 0; i < b.min.size(); ++i) {
    const integer lo = floor_of(rational(b.min(i)) * s) - widen;
    const integer hi = ceil_of(rational(b.max(i)) * s) + widen;
    out.push_back({rational(lo) / s, rational(hi) / s});
  }
  return out;
}

// Records every value the step computes, by quantity and entry (the step emits them in a fixed
// order: each quantity's entries in turn, those of a sweep once per sweep).
class recorder {
public:
  explicit recorder(const step_dims& d) {
    size_[static_cast<std::size_t>(quantity::x)] = d.nx();
    size_[static_cast<std::size_t>(quantity::x_unc)] = d.nu;
    size_[static_cast<std::size_t>(quantity::gamma)] = d.m;
    size_[static_cast<std::size_t>(quantity::m_x_unc)] = d.m;
    size_[static_cast<std::size_t>(quantity::K)] = d.m;
    size_[static_cast<std::size_t>(quantity::w)] = d.m;
    size_[static_cast<std::size_t>(quantity::lambda)] = d.m;
    size_[static_cast<std::size_t>(quantity::dlambda2)] = 1;
    size_[static_cast<std::size_t>(quantity::correction)] = d.nu;
    size_[static_cast<std::size_t>(quantity::dU)] = d.nu;
    size_[static_cast<std::size_t>(quantity::u)] = d.p;
    for (std::size_t q = 0; q < size_.size(); ++q)
      range_[q].assign(static_cast<std::size_t>(size_[q]), {HUGE_VAL, -HUGE_VAL});
  }
  void start() { count_.fill(0); }
  void value(quantity q, const qvalue& v) {
    const auto k = static_cast<std::size_t>(q);
    const auto i = static_cast<std::size_t>(count_[k]++ % size_[k]);
    const double x = scalar_traits<qvalue>::to_double(v);
    auto& r = range_[k][i];
    r.first = std::min(r.first, x);
    r.second = std::max(r.second, x);
  }
  void sweep_done(int, const qvalue*, int, const qvalue&) {}
  [[nodiscard]] const std::pair<double, double>& range(quantity q, int i) const {
    return range_[static_cast<std::size_t>(q)][static_cast<std::size_t>(i)];
  }
  [[nodiscard]] int size(quantity q) const { return size_[static_cast<std::size_t>(q)]; }

private:
  std::array<int, quantity_count> size_{};
  std::array<int, quantity_count> count_{};
  std::array<std::vector<std::pair<double, double>>, quantity_count> range_;
};

// The controller step at given inputs (raw values of the format), as the target runs it.
class step_runner {
public:
  step_runner(const controller_data<qvalue>& cd) : cd_(cd), ws_(cd.solver.dims) {
    const step_dims& d = cd.solver.dims;
    x_.assign(static_cast<std::size_t>(d.nx()), qvalue{});
    xm_prev_.assign(static_cast<std::size_t>(d.n), qvalue{});
    u_prev_.assign(static_cast<std::size_t>(d.p), qvalue{});
    u_.assign(static_cast<std::size_t>(d.p), qvalue{});
    du_.assign(static_cast<std::size_t>(d.p), qvalue{});
  }
  // one step from xm(k) = xm, xm(k-1) = xm - dx, r, u(k-1)
  void run(const std::vector<qvalue>& xm, const std::vector<qvalue>& dx,
           const std::vector<qvalue>& r, const std::vector<qvalue>& u_prev, recorder& rec) {
    for (std::size_t i = 0; i < xm.size(); ++i) xm_prev_[i] = xm[i] - dx[i];
    u_prev_ = u_prev;
    step(xm, r, rec);
  }
  // one closed-loop step: xm_prev and u_prev carried from the last one
  void step(const std::vector<qvalue>& xm, const std::vector<qvalue>& r, recorder& rec) {
    const controller_buffers<qvalue> b{ws_.buffers(),  x_.data(), xm_prev_.data(),
                                       u_prev_.data(), u_.data(), du_.data()};
    rec.start();
    const fixed_event_scope scope;
    (void)controller_step(cd_.view(), b, xm.data(), r.data(), rec);
    events_ = scope.counts();
  }
  [[nodiscard]] const fixed_event_counts& events() const { return events_; }
  void set_state(const std::vector<qvalue>& xm_prev, const std::vector<qvalue>& u_prev) {
    xm_prev_ = xm_prev;
    u_prev_ = u_prev;
  }
  [[nodiscard]] const std::vector<qvalue>& xm_prev() const { return xm_prev_; }
  [[nodiscard]] const std::vector<qvalue>& x() const { return x_; }
  [[nodiscard]] const std::vector<qvalue>& u() const { return u_; }
  [[nodiscard]] const std::vector<qvalue>& u_prev() const { return u_prev_; }
  [[nodiscard]] const hildreth_workspace<qvalue>& workspace() const { return ws_; }

private:
  const controller_data<qvalue>& cd_;
  hildreth_workspace<qvalue> ws_;
  std::vector<qvalue> x_, xm_prev_, u_prev_, u_, du_;
  fixed_event_counts events_;
};

std::string describe(const std::vector<rational>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(to_double(v[i]));
  return s + ")";
}

// The first step input in the envelope at which the step overflows: a refutation.
void note_overflow(certify_result& res, const step_runner& run, const std::vector<rational>& xm,
                   const std::vector<rational>& dx, const std::vector<rational>& r,
                   const std::vector<rational>& u_prev) {
  const fixed_event_counts& e = run.events();
  if (e.total() == 0 || res.refutation) return;
  res.refutation = "the step overflows at xm = " + describe(xm) +
                   ", xm - xm_prev = " + describe(dx) + ", r = " + describe(r) +
                   ", u(k-1) = " + describe(u_prev) + ": " + std::to_string(e.saturations) +
                   " saturations, " + std::to_string(e.wraps) + " wraps, " +
                   std::to_string(e.checked_overflows) + " checked overflows";
}

std::vector<qvalue> grid_values(const std::vector<rational>& v, const qformat_exact& f) {
  std::vector<qvalue> out;
  for (const rational& x : v)
    out.push_back(qvalue::from_raw(floor_of(x * pow2(f.fraction_bits)).convert_to<std::int64_t>()));
  return out;
}

template <class V>
std::vector<rational> values_of(const V& v, const qformat_exact& f) {
  std::vector<rational> out;
  for (const qvalue& x : v) out.push_back(f.value(integer(x.raw())));
  return out;
}

bool inside(const std::vector<rational>& v, const std::vector<interval>& box) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i] < box[i].lo || box[i].hi < v[i]) return false;
  return true;
}

quantity quantity_named(const std::string& s, bool& found) {
  for (int q = 0; q < quantity_count; ++q)
    if (s == to_string(static_cast<quantity>(q))) {
      found = true;
      return static_cast<quantity>(q);
    }
  found = false;
  return quantity::x;
}

// The data of the step in f; the caller holds f's qformat_scope.
step_data collect_from(const controller_offline& off, const scenario& sc, const qformat& f,
                       const controller_data<qvalue>& cd) {
  step_data d;
  d.scenario = sc.name;
  d.format = exact_format_of(f);
  const step_dims& dims = off.solver.dims;
  d.n = dims.n;
  d.q = dims.q;
  d.p = dims.p;
  d.nu = dims.nu;
  d.m = dims.m;
  d.max_sweeps = off.settings.max_sweeps;
  d.C = exact_matrix(off.Cm);
  d.E = exact_matrix(off.qp.E);
  d.Fx = exact_matrix(off.qp.Fx);
  d.Fr = exact_matrix(off.qp.Fr);
  d.M = exact_matrix(off.solver.M);
  d.g0 = exact_matrix(off.solver.g0);
  d.Gu = exact_matrix(off.solver.Gu);
  d.Gx = exact_matrix(off.solver.Gx);
  const hildreth_data<qvalue>& h = cd.solver;
  const qformat_exact& e = d.format;
  const int nx = dims.nx();
  d.Cm = rounded_matrix(cd.Cm, d.q, d.n, e);
  d.Kx = rounded_matrix(h.Kx, d.nu, nx, e);
  d.Kr = rounded_matrix(h.Kr, d.nu, d.q, e);
  d.Mr = rounded_matrix(h.M, d.m, d.nu, e);
  d.g0r = rounded_matrix(h.g0, d.m, 1, e);
  d.Gur = rounded_matrix(h.Gu, d.m, d.p, e);
  d.Gxr = rounded_matrix(h.Gx, d.m, nx, e);
  d.Tdual = rounded_matrix(h.Tdual, d.m, d.m, e);
  d.neg_diag = rounded_matrix(h.neg_diag, d.m, 1, e);
  d.inv_diag = rounded_matrix(h.inv_diag, d.m, 1, e);
  d.EinvMt = rounded_matrix(h.EinvMt, d.nu, d.m, e);
  const scenario_envelope& env = *sc.envelope;
  d.xm = outward(env.state, e, 0);
  d.dx = outward(env.state_increment, e, 1); // xm(k) - xm(k-1) of two rounded values
  d.r = outward(env.reference, e, 0);
  d.u_prev = outward(env.u_prev, e, 0);
  return d;
}

void require_certifiable(const scenario& sc) {
  if (!sc.envelope)
    throw scenario_error(sc.file, "envelope",
                         "an envelope (boxes on the state, its increment, the reference and "
                         "u(k-1)) to certify the step over");
  const mpc_problem& pb = sc.problem;
  if (pb.solver.relaxation != 1 || pb.solver.stop != stop_rule::dlambda || pb.solver.two_sided ||
      pb.solver.polish_rounds > 0 || pb.options.warm_start || pb.options.project_applied_move)
    throw setup_error("solver", "the certificate covers the seed's step (cold start, no "
                                "relaxation, the stop test on ||dlambda||^2, no projection of "
                                "the applied move, no polish); this scenario sets a remedy");
}

// Derives the bounds, with the best S_bar found.
derivation bounds_of(const step_data& d) {
  const std::optional<dual_choice> choice = propose_dual(d);
  derivation r = derive(d, choice ? *choice : dual_choice{});
  if (!choice && r.dual.reason.find("Slater") == std::string::npos) {
    const dual_constants& c = r.dual;
    const double need = 2 * to_double(c.t_defect) * (to_double(c.phi_max) + to_double(c.descent));
    const double room = (1 - to_double(c.k_defect)) * (1 - to_double(c.k_defect));
    std::ostringstream why;
    why << "no S_bar closes: S <= phi + Q + a S + b S^2 / 2 has no solution below its basin "
           "(phi = "
        << to_double(c.phi_max) << ", a = " << to_double(c.k_defect)
        << ", b = " << to_double(c.t_defect) << ": closing needs 2 b (phi + Q) < (1 - a)^2, here "
        << need << " against " << room << "; b is the rounded dual Hessian's defect over the "
        << "product of two rows' slacks), nor S <= phi / t + Q + a S + beta S^2 / 2 for any t "
           "tried with a beta that makes T~ - t T + beta W^2 positive definite";
    r.dual.reason = why.str();
    if (!r.overflow_free && r.first_failure.rfind("lambda:", 0) == 0)
      r.first_failure = "lambda: the dual bound does not close (" + r.dual.reason + ")";
  }
  return r;
}

struct observed_bounds {
  const derivation& r;
  // the observed range of one traced quantity's entry against its bound
  void compare(certify_result& res, const recorder& rec) const {
    std::map<std::string, tightness> classes;
    for (const quantity_bound& b : r.bounds) {
      bool traced = false;
      const quantity q = quantity_named(b.quantity, traced);
      tightness& t = classes[b.quantity];
      t.quantity = b.quantity;
      t.bound = std::max(t.bound, to_double(b.value.max_abs()));
      if (!traced || b.index >= rec.size(q)) continue;
      const auto& [lo, hi] = rec.range(q, b.index);
      if (lo > hi) continue; // never computed (the sweeps did not run)
      t.observed = std::max({t.observed, std::abs(lo), std::abs(hi)});
      if (rational(lo) < b.value.lo || b.value.hi < rational(hi)) {
        if (res.outside++ == 0)
          res.first_outside = b.quantity + "[" + std::to_string(b.index + 1) + "] observed " +
                              std::to_string(lo) + " to " + std::to_string(hi) + ", bound " +
                              std::to_string(to_double(b.value.lo)) + " to " +
                              std::to_string(to_double(b.value.hi));
      }
    }
    for (const quantity_bound& b : r.bounds) { // in the step's order
      auto it = classes.find(b.quantity);
      if (it == classes.end()) continue;
      res.tight.push_back(it->second);
      classes.erase(it);
    }
  }
};

// Every corner of the envelope and `samples` interior points of the grid.
void sample_envelope(certify_result& res, const controller_data<qvalue>& cd, recorder& rec,
                     const certify_options& o) {
  const step_data& d = res.data;
  const qformat_exact& f = d.format;
  step_runner run(cd);
  const std::array<const std::vector<interval>*, 4> boxes = {&d.xm, &d.dx, &d.r, &d.u_prev};
  std::size_t dims = 0;
  for (const auto* b : boxes) dims += b->size();
  std::vector<rational> v(dims);
  const auto point = [&] {
    std::size_t at = 0;
    std::array<std::vector<rational>, 4> parts;
    for (std::size_t b = 0; b < boxes.size(); ++b)
      for (std::size_t i = 0; i < boxes[b]->size(); ++i) parts[b].push_back(v[at++]);
    run.run(grid_values(parts[0], f), grid_values(parts[1], f), grid_values(parts[2], f),
            grid_values(parts[3], f), rec);
    note_overflow(res, run, parts[0], parts[1], parts[2], parts[3]);
    ++res.points;
  };
  if (o.corners && dims <= 16) {
    for (unsigned long corner = 0; corner < (1UL << dims); ++corner) {
      std::size_t at = 0;
      for (const auto* b : boxes)
        for (const interval& i : *b) {
          v[at] = ((corner >> at) & 1UL) != 0 ? i.hi : i.lo;
          ++at;
        }
      point();
    }
  }
  std::mt19937_64 rng(o.seed);
  for (int s = 0; s < o.samples; ++s) {
    std::size_t at = 0;
    for (const auto* b : boxes)
      for (const interval& i : *b) {
        const integer lo = floor_of(i.lo * pow2(f.fraction_bits));
        const integer span = floor_of(i.hi * pow2(f.fraction_bits)) - lo;
        const auto k = span == 0 ? 0 : rng() % (span.convert_to<std::uint64_t>() + 1);
        v[at++] = rational(lo + integer(k)) * f.lsb();
      }
    point();
  }
}

// The scenario's closed loop with the controller in the format: every step judged a
// posteriori on the exact QP; the steps whose inputs lie in the envelope also feed the
// observed ranges.
void closed_loop(certify_result& res, const controller_data<qvalue>& cd, const scenario& sc,
                 recorder& rec) {
  const step_data& d = res.data;
  const qformat_exact& f = d.format;
  const rmatrix H = inverse(d.E);
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  const plant_model& plant = setup.plant ? *setup.plant : sc.problem.model;
  recorder scratch(cd.solver.dims);
  step_runner run(cd);
  const auto round_in = [](const vector<double>& v) {
    std::vector<qvalue> out;
    for (Eigen::Index i = 0; i < v.size(); ++i) out.emplace_back(v(i));
    return out;
  };
  run.set_state(round_in(setup.xm_prev), round_in(setup.u_prev));
  const std::vector<qvalue> r = round_in(setup.reference);
  vector<double> xm = setup.xm0;
  for (int k = 0; k < setup.steps; ++k) {
    const std::vector<qvalue> xm_t = round_in(xm);
    std::vector<qvalue> dx;
    for (std::size_t i = 0; i < xm_t.size(); ++i) dx.push_back(xm_t[i] - run.xm_prev()[i]);
    const std::vector<qvalue> u_prev = run.u_prev();
    const bool in = inside(values_of(xm_t, f), d.xm) && inside(values_of(dx, f), d.dx) &&
                    inside(values_of(r, f), d.r) && inside(values_of(u_prev, f), d.u_prev);
    run.step(xm_t, r, in ? rec : scratch);
    if (in) {
      ++res.points;
      note_overflow(res, run, values_of(xm_t, f), values_of(dx, f), values_of(r, f),
                    values_of(u_prev, f));
    }
    const step_point pt{values_of(run.x(), f), values_of(r, f), values_of(u_prev, f),
                        values_of(run.workspace().dU, f), values_of(run.workspace().lambda, f)};
    const posteriori e = evaluate(d, H, pt);
    posteriori_step s{k, in, e.violation, e.gap, std::nullopt, pt};
    if (!(e.violation > 0)) {
      double b = std::sqrt(std::max(0.0, 2 * to_double(e.gap) / to_double(res.mu)));
      rational br = round_up(rational(b), 64);
      while (br * br * res.mu < 2 * e.gap)
        br = round_up(rational(br * rational(1001, 1000) + pow2(-64)), 64);
      s.distance_bound = br;
    }
    res.loop.push_back(std::move(s));
    vector<double> u(static_cast<Eigen::Index>(run.u().size()));
    for (std::size_t j = 0; j < run.u().size(); ++j)
      u(static_cast<Eigen::Index>(j)) = scalar_traits<qvalue>::to_double(run.u()[j]);
    xm = (plant.Am * xm + plant.Bm * u).eval();
  }
}

rational eigen_floor(const rmatrix& E) {
  Eigen::MatrixXd e(E.rows, E.cols);
  for (int i = 0; i < E.rows; ++i)
    for (int j = 0; j < E.cols; ++j) e(i, j) = to_double(E(i, j));
  const double lo =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(e, Eigen::EigenvaluesOnly).eigenvalues()(0);
  rational mu = round_down(rational(lo * (1 - 1e-9)), 64);
  while (mu > 0 && !eigen_lower_bound(E, mu)) mu /= 2;
  return mu;
}

} // namespace

qformat_exact exact_format(const qformat& f) { return exact_format_of(f); }

step_data collect(const scenario& sc, const qformat& f) {
  require_certifiable(sc);
  const controller_offline off = prepare_controller(sc.problem);
  const qformat_context ctx(f);
  const qformat_scope scope(ctx);
  const controller_data<qvalue> cd = make_controller_data<qvalue>(off);
  return collect_from(off, sc, f, cd);
}

certify_result certify(const scenario& sc, const qformat& f, const certify_options& o) {
  require_certifiable(sc);
  const controller_offline off = prepare_controller(sc.problem);
  certify_result res;
  {
    const qformat_context ctx(f);
    const qformat_scope scope(ctx);
    const controller_data<qvalue> cd = make_controller_data<qvalue>(off);
    res.data = collect_from(off, sc, f, cd);
    res.bounds = bounds_of(res.data);
    res.mu = eigen_floor(res.data.E);
    recorder rec(cd.solver.dims);
    sample_envelope(res, cd, rec, o);
    closed_loop(res, cd, sc, rec);
    observed_bounds{res.bounds}.compare(res, rec);
  }
  if (o.word) {
    for (int i = 0; i <= *o.word - 2; ++i) {
      qformat g = f;
      g.integer_bits = i;
      g.fraction_bits = *o.word - 1 - i;
      certify_result::format_verdict v{g.name(), false, {}};
      try {
        const qformat_context ctx(g);
        const qformat_scope scope(ctx);
        const controller_data<qvalue> cd = make_controller_data<qvalue>(off);
        const derivation r = bounds_of(collect_from(off, sc, g, cd));
        v.proven = r.overflow_free;
        v.why = r.first_failure;
      } catch (const format_range_error& e) {
        v.why = std::string("the offline data do not fit: ") + e.what();
      } catch (const std::invalid_argument& e) {
        v.why = std::string("the rounded data are no step to certify: ") + e.what();
      }
      if (v.proven && !res.smallest) res.smallest = v.name;
      res.word.push_back(std::move(v));
    }
  }
  return res;
}

range_summary certified_ranges(const scenario& sc, const qformat& f) {
  certify_options o;
  o.samples = 64;
  o.corners = false;
  const certify_result r = certify(sc, f, o);
  range_summary out;
  out.overflow_free = r.bounds.overflow_free;
  out.verdict = r.verdict();
  out.first_failure = r.why();
  out.classes = r.tight;
  return out;
}

nlohmann::json certificate_json(const certify_result& r) {
  nlohmann::json j = to_json(r.data, r.bounds);
  const qformat_exact& f = r.data.format;
  const auto raws = [&](const std::vector<rational>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const rational& x : v)
      a.push_back(floor_of(x * pow2(f.fraction_bits)).convert_to<std::int64_t>());
    return a;
  };
  nlohmann::json steps = nlohmann::json::array();
  for (const posteriori_step& s : r.loop) {
    nlohmann::json e = {{"k", s.k},
                        {"in_envelope", s.in_envelope},
                        {"x_raw", raws(s.point.x)},
                        {"r_raw", raws(s.point.r)},
                        {"u_prev_raw", raws(s.point.u_prev)},
                        {"dU_raw", raws(s.point.dU)},
                        {"lambda_raw", raws(s.point.lambda)},
                        {"violation", to_string(s.violation)},
                        {"violation_value", to_double(s.violation)},
                        {"gap", to_string(s.gap)},
                        {"gap_value", to_double(s.gap)}};
    e["distance_bound"] =
        s.distance_bound ? nlohmann::json(to_string(*s.distance_bound)) : nlohmann::json();
    e["distance_bound_value"] =
        s.distance_bound ? nlohmann::json(to_double(*s.distance_bound)) : nlohmann::json();
    steps.push_back(std::move(e));
  }
  j["optimality"] = {{"kind", "a posteriori, per closed-loop step: the duality gap and the row "
                              "violations of the computed answer, evaluated exactly on the exact "
                              "QP; for a feasible answer ||dU - dU*||_2 <= sqrt(2 gap / mu). No "
                              "a-priori bound over the envelope is claimed."},
                     {"mu", to_string(r.mu)},
                     {"mu_value", to_double(r.mu)},
                     {"steps", std::move(steps)}};
  nlohmann::json tight = nlohmann::json::array();
  for (const tightness& t : r.tight)
    tight.push_back({{"quantity", t.quantity},
                     {"bound", t.bound},
                     {"observed", t.observed > 0 ? nlohmann::json(t.observed) : nlohmann::json()},
                     {"ratio", t.observed > 0 ? nlohmann::json(t.ratio()) : nlohmann::json()}});
  j["evidence"] = {{"points", r.points},
                   {"refutation", r.refutation ? nlohmann::json(*r.refutation) : nlohmann::json()},
                   {"outside", r.outside},
                   {"first_outside", r.first_outside},
                   {"tightness", std::move(tight)}};
  if (!r.word.empty()) {
    nlohmann::json w = nlohmann::json::array();
    for (const auto& v : r.word)
      w.push_back({{"format", v.name}, {"proven", v.proven}, {"why", v.why}});
    j["word"] = {{"formats", std::move(w)},
                 {"smallest_proven", r.smallest ? nlohmann::json(*r.smallest) : nlohmann::json()}};
  }
  return j;
}

std::string certify_text(const certify_result& r) {
  std::ostringstream o;
  const qformat_exact& f = r.data.format;
  o << "certificate of one controller step of " << r.data.scenario << " in " << f.name()
    << " over the scenario's envelope (" << r.data.max_sweeps << " sweeps, m = " << r.data.m
    << " rows)\n";
  o << "verdict: " << r.verdict()
    << (r.bounds.overflow_free ? " overflow-free in the envelope" : ": " + r.why()) << "\n";
  if (r.refutation && !r.bounds.overflow_free)
    o << "(the bounds' first failure: " << r.bounds.first_failure << ")\n";
  const dual_constants& c = r.bounds.dual;
  if (c.closes)
    o << "dual bound: gamma' lambda <= " << to_double(c.s_bar)
      << " at every update (1/2 F'E^-1 F <= " << to_double(c.phi_max)
      << ", rounding over the budget " << to_double(c.descent) << "; the rounded dual Hessian's "
      << (c.split == 0 ? "defect bounded entrywise, b = " + std::to_string(to_double(c.t_defect))
                       : "defect by T~ - t T + beta W^2 positive definite at t = " +
                             std::to_string(to_double(c.split)) +
                             ", beta = " + std::to_string(to_double(c.beta)))
      << ")\n";
  else
    o << "dual bound: does not close (" << c.reason << ")\n";
  o << "\nquantity          bound |v|   observed |v|   bound/observed   integer bits needed ("
    << f.name() << " has " << f.integer_bits << ")\n";
  for (const tightness& t : r.tight) {
    int bits = 0;
    for (const quantity_bound& b : r.bounds.bounds)
      if (b.quantity == t.quantity)
        bits = std::max(bits, f.integer_bits_needed(b.value.lo, b.value.hi));
    char line[200];
    if (t.observed > 0)
      std::snprintf(line, sizeof line, "%-16s %12.6g %14.6g %16.3g   %d\n", t.quantity.c_str(),
                    t.bound, t.observed, t.ratio(), bits);
    else
      std::snprintf(line, sizeof line, "%-16s %12.6g %14s %16s   %d\n", t.quantity.c_str(), t.bound,
                    "(not traced)", "-", bits);
    o << line;
  }
  o << "\nobserved over " << r.points
    << " step inputs in the envelope (its corners, interior points "
    << "and the closed loop's steps inside it): "
    << (r.outside == 0 ? "every value inside its bound"
                       : std::to_string(r.outside) + " outside, first " + r.first_outside)
    << "\n";
  int feasible = 0;
  double worst = 0;
  for (const posteriori_step& s : r.loop)
    if (s.distance_bound) {
      ++feasible;
      worst = std::max(worst, to_double(*s.distance_bound));
    }
  o << "distance to the optimum (a posteriori, per closed-loop step): " << feasible << " of "
    << r.loop.size() << " computed answers feasible";
  if (feasible > 0) o << ", ||dU - dU*||_2 <= " << worst << " on each of them";
  o << "; the others violate a row, so weak duality bounds nothing there\n";
  if (!r.word.empty()) {
    o << "\nsplits of the " << (r.word.size() + 1) << "-bit word: ";
    for (const auto& v : r.word) o << v.name << (v.proven ? " proven" : " -") << "  ";
    o << "\nsmallest proven: " << (r.smallest ? *r.smallest : std::string("none")) << "\n";
  }
  return o.str();
}

} // namespace qmpc::proofs
