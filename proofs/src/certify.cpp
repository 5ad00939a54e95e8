// qmpc certify: the data from the core (the exact QP and the controller's own rounded data),
// the bounds from the checker's derivation, and the evidence around them: a sampled run of the
// step over the envelope, the closed loop judged a posteriori, the splits of the word.
#include <qmpc/proofs/certify.hpp>

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace qmpc::proofs {
const char* const certifiable_scalars =
    "a Q format (qI.F[:rounding][:overflow]) or f32 or f64: the certificate is written in the "
    "format's exact arithmetic (not f16 or bf16: the rounding of sums over the budget's updates "
    "is bounded only while updates x unit roundoff stays well below 1, and 40 x 36 updates "
    "times 2^-11 or 2^-8 does not; mp50 is the reference itself)";

namespace {

rmatrix exact_matrix(const matrix<reference>& a) {
  rmatrix out(static_cast<int>(a.rows()), static_cast<int>(a.cols()));
  for (int i = 0; i < out.rows; ++i)
    for (int j = 0; j < out.cols; ++j) out(i, j) = rational(a(i, j)); // an exact binary fraction
  return out;
}

// The sampled runs on the host are the model's arithmetic: no excess precision.
static_assert(FLT_EVAL_METHOD == 0, "qmpc certify: the host must evaluate float and double in "
                                    "their own precision");

// A value of the step's type, exactly (qvalue: the format installed by the caller's scope).
template <class T>
rational exact_of(const T& x, const qformat_exact& f) {
  if constexpr (std::is_same_v<T, qvalue>) {
    return f.value(integer(x.raw()));
  } else {
    return rational(scalar_traits<T>::to_double(x)); // f32 and f64 values are doubles
  }
}

// A value of the format (a certificate's rational) in the step's type, exactly.
template <class T>
T of_exact(const rational& x, const qformat_exact& f) {
  if constexpr (std::is_same_v<T, qvalue>) {
    return qvalue::from_raw(f.raw(x).convert_to<std::int64_t>());
  } else {
    return scalar_traits<T>::from_double(to_double(x));
  }
}

// A double rounded into the step's type, as the closed loop's inputs are.
template <class T>
T rounded_in(double v) {
  if constexpr (std::is_same_v<T, qvalue>) {
    return qvalue(v);
  } else {
    return scalar_traits<T>::from_double(v);
  }
}

template <class T>
rmatrix rounded_matrix(const std::vector<T>& v, int rows, int cols, const qformat_exact& f) {
  rmatrix out(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      out(i, j) = exact_of(v[static_cast<std::size_t>(i * cols + j)], f);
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
// Binary floating point: the values the step's rounding of those doubles can take (rounding is
// monotone), widened by `widen` (a bound on the error of what the step stores).
std::vector<interval> outward(const scenario_box& b, const qformat_exact& f, int widen,
                              const rational& binary_widen = 0) {
  std::vector<interval> out;
  if (f.binary()) {
    for (Eigen::Index i = 0; i < b.min.size(); ++i)
      out.push_back(
          {f.round(rational(b.min(i)) - binary_widen), f.round(rational(b.max(i)) + binary_widen)});
    return out;
  }
  const rational s = pow2(f.fraction_bits);
  for (Eigen::Index i = 0; i < b.min.size(); ++i) {
    const integer lo = floor_of(rational(b.min(i)) * s) - widen;
    const integer hi = ceil_of(rational(b.max(i)) * s) + widen;
    out.push_back({rational(lo) / s, rational(hi) / s});
  }
  return out;
}

// Binary: xm(k) - xm(k-1) is stored as fl(fl(s_k) - fl(s_(k-1))) for states s in the state box:
// the difference of the two rounded states is off the states' increment by at most twice one
// rounding of the largest state.
rational increment_widening(const scenario_box& state, const qformat_exact& f) {
  rational largest = 0;
  for (Eigen::Index i = 0; i < state.min.size(); ++i)
    largest =
        max_of(largest, max_of(abs_of(rational(state.min(i))), abs_of(rational(state.max(i)))));
  return 2 * (f.unit_roundoff() * largest + f.rounding_error());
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
  void start() {
    count_.fill(0);
    nonfinite_ = 0;
  }
  template <class T>
  void value(quantity q, const T& v) {
    const auto k = static_cast<std::size_t>(q);
    const auto i = static_cast<std::size_t>(count_[k]++ % size_[k]);
    const double x = scalar_traits<T>::to_double(v);
    if (!std::isfinite(x)) {
      ++nonfinite_;
      return;
    }
    auto& r = range_[k][i];
    r.first = std::min(r.first, x);
    r.second = std::max(r.second, x);
  }
  template <class T>
  void sweep_done(int, const T*, int, const T&) {}
  /// values that were no finite number since start() (binary floating point's overflow)
  [[nodiscard]] int nonfinite() const { return nonfinite_; }
  [[nodiscard]] const std::pair<double, double>& range(quantity q, int i) const {
    return range_[static_cast<std::size_t>(q)][static_cast<std::size_t>(i)];
  }
  [[nodiscard]] int size(quantity q) const { return size_[static_cast<std::size_t>(q)]; }

private:
  std::array<int, quantity_count> size_{};
  std::array<int, quantity_count> count_{};
  std::array<std::vector<std::pair<double, double>>, quantity_count> range_;
  int nonfinite_ = 0;
};

// The controller step at given inputs (values of the format), as the target runs it.
template <class T>
class step_runner {
public:
  step_runner(const controller_data<T>& cd) : cd_(cd), ws_(cd.solver.dims) {
    const step_dims& d = cd.solver.dims;
    x_.assign(static_cast<std::size_t>(d.nx()), T{});
    xm_prev_.assign(static_cast<std::size_t>(d.n), T{});
    u_prev_.assign(static_cast<std::size_t>(d.p), T{});
    u_.assign(static_cast<std::size_t>(d.p), T{});
    du_.assign(static_cast<std::size_t>(d.p), T{});
  }
  // one step from xm(k) = xm, xm(k-1) = xm_prev, r, u(k-1)
  void run(const std::vector<T>& xm, const std::vector<T>& xm_prev, const std::vector<T>& r,
           const std::vector<T>& u_prev, recorder& rec) {
    xm_prev_ = xm_prev;
    u_prev_ = u_prev;
    step(xm, r, rec);
  }
  // one closed-loop step: xm_prev and u_prev carried from the last one
  void step(const std::vector<T>& xm, const std::vector<T>& r, recorder& rec) {
    const controller_buffers<T> b{ws_.buffers(),  x_.data(), xm_prev_.data(),
                                  u_prev_.data(), u_.data(), du_.data()};
    rec.start();
    if constexpr (std::is_same_v<T, qvalue>) {
      const fixed_event_scope scope;
      (void)controller_step(cd_.view(), b, xm.data(), r.data(), rec);
      const fixed_event_counts& e = scope.counts();
      overflow_.clear();
      if (e.total() > 0)
        overflow_ = std::to_string(e.saturations) + " saturations, " + std::to_string(e.wraps) +
                    " wraps, " + std::to_string(e.checked_overflows) + " checked overflows";
    } else {
      (void)controller_step(cd_.view(), b, xm.data(), r.data(), rec);
      overflow_.clear();
      if (rec.nonfinite() > 0)
        overflow_ = std::to_string(rec.nonfinite()) + " values that are no finite number";
    }
  }
  /// how the last step overflowed (empty: it did not)
  [[nodiscard]] const std::string& overflow() const { return overflow_; }
  void set_state(const std::vector<T>& xm_prev, const std::vector<T>& u_prev) {
    xm_prev_ = xm_prev;
    u_prev_ = u_prev;
  }
  [[nodiscard]] const std::vector<T>& xm_prev() const { return xm_prev_; }
  [[nodiscard]] const std::vector<T>& x() const { return x_; }
  [[nodiscard]] const std::vector<T>& u() const { return u_; }
  [[nodiscard]] const std::vector<T>& u_prev() const { return u_prev_; }
  [[nodiscard]] const hildreth_workspace<T>& workspace() const { return ws_; }

private:
  const controller_data<T>& cd_;
  hildreth_workspace<T> ws_;
  std::vector<T> x_, xm_prev_, u_prev_, u_, du_;
  std::string overflow_;
};

std::string describe(const std::vector<rational>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(to_double(v[i]));
  return s + ")";
}

// The first step input in the envelope at which the step overflows: a refutation.
template <class T>
void note_overflow(certify_result& res, const step_runner<T>& run, const std::vector<rational>& xm,
                   const std::vector<rational>& dx, const std::vector<rational>& r,
                   const std::vector<rational>& u_prev) {
  if (run.overflow().empty() || res.refutation) return;
  res.refutation = "the step overflows at xm = " + describe(xm) +
                   ", xm - xm_prev = " + describe(dx) + ", r = " + describe(r) +
                   ", u(k-1) = " + describe(u_prev) + ": " + run.overflow();
}

template <class T>
std::vector<T> grid_values(const std::vector<rational>& v, const qformat_exact& f) {
  std::vector<T> out;
  for (const rational& x : v) out.push_back(of_exact<T>(x, f));
  return out;
}

template <class V>
std::vector<rational> values_of(const V& v, const qformat_exact& f) {
  std::vector<rational> out;
  for (const auto& x : v) out.push_back(exact_of(x, f));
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

// The data of the step in the format e; for qvalue the caller holds the format's qformat_scope.
template <class T>
step_data collect_from(const controller_offline& off, const scenario& sc, const qformat_exact& e,
                       const controller_data<T>& cd) {
  step_data d;
  d.scenario = sc.name;
  d.format = e;
  const step_dims& dims = off.solver.dims;
  d.n = dims.n;
  d.q = dims.q;
  d.p = dims.p;
  d.nu = dims.nu;
  d.m = dims.m;
  d.max_sweeps = off.settings.max_sweeps;
  d.incremental = cd.solver.update == dual_update::incremental;
  d.C = exact_matrix(off.Cm);
  d.E = exact_matrix(off.qp.E);
  d.Fx = exact_matrix(off.qp.Fx);
  d.Fr = exact_matrix(off.qp.Fr);
  d.M = exact_matrix(off.solver.M);
  d.g0 = exact_matrix(off.solver.g0);
  d.Gu = exact_matrix(off.solver.Gu);
  d.Gx = exact_matrix(off.solver.Gx);
  const hildreth_data<T>& h = cd.solver;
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
  // xm(k) - xm(k-1) of two rounded values
  d.dx = outward(env.state_increment, e, 1, increment_widening(env.state, e));
  d.r = outward(env.reference, e, 0);
  d.u_prev = outward(env.u_prev, e, 0);
  return d;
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
template <class T>
void sample_envelope(certify_result& res, const controller_data<T>& cd, recorder& rec,
                     const certify_options& o) {
  const step_data& d = res.data;
  const qformat_exact& f = d.format;
  step_runner<T> run(cd);
  const std::array<const std::vector<interval>*, 4> boxes = {&d.xm, &d.dx, &d.r, &d.u_prev};
  std::size_t dims = 0;
  for (const auto* b : boxes) dims += b->size();
  std::vector<rational> v(dims);
  const auto point = [&] {
    std::size_t at = 0;
    std::array<std::vector<rational>, 4> parts;
    for (std::size_t b = 0; b < boxes.size(); ++b)
      for (std::size_t i = 0; i < boxes[b]->size(); ++i) parts[b].push_back(v[at++]);
    const std::vector<T> xm = grid_values<T>(parts[0], f);
    std::vector<T> xm_prev;
    if constexpr (std::is_same_v<T, qvalue>) {
      const std::vector<T> dx = grid_values<T>(parts[1], f);
      for (std::size_t i = 0; i < xm.size(); ++i) xm_prev.push_back(xm[i] - dx[i]);
    } else {
      // xm(k-1) near xm - dx, so that the step's stored fl(xm - xm(k-1)) lies in the box (the
      // neighbouring values of the format are tried); a point where none does is not counted
      for (std::size_t i = 0; i < xm.size(); ++i) {
        T prev = xm[i] - of_exact<T>(parts[1][i], f);
        for (int k = 0; k < 8; ++k) {
          const rational stored = exact_of(static_cast<T>(xm[i] - prev), f);
          if (stored < d.dx[i].lo)
            prev = std::nextafter(prev, -std::numeric_limits<T>::infinity());
          else if (d.dx[i].hi < stored)
            prev = std::nextafter(prev, std::numeric_limits<T>::infinity());
          else
            break;
        }
        const rational stored = exact_of(static_cast<T>(xm[i] - prev), f);
        if (stored < d.dx[i].lo || d.dx[i].hi < stored) return;
        xm_prev.push_back(prev);
      }
    }
    run.run(xm, xm_prev, grid_values<T>(parts[2], f), grid_values<T>(parts[3], f), rec);
    note_overflow(res, run, parts[0], parts[1], parts[2], parts[3]);
    ++res.points;
  };
  if (o.corners && dims <= static_cast<std::size_t>(max_corner_entries)) {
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
        if (f.binary()) { // a double in [lo, hi] rounded into the format (monotone: inside)
          const double t = static_cast<double>(rng() >> 11) * 0x1p-53;
          const double x = to_double(i.lo) + t * (to_double(i.hi) - to_double(i.lo));
          v[at++] = min_of(max_of(f.round(rational(x)), i.lo), i.hi);
          continue;
        }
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
template <class T>
void closed_loop(certify_result& res, const controller_data<T>& cd, const scenario& sc,
                 recorder& rec) {
  const step_data& d = res.data;
  const qformat_exact& f = d.format;
  const rmatrix H = inverse(d.E);
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  const plant_model& plant = setup.plant ? *setup.plant : sc.problem.model;
  recorder scratch(cd.solver.dims);
  step_runner<T> run(cd);
  const auto round_in = [](const vector<double>& v) {
    std::vector<T> out;
    for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(rounded_in<T>(v(i)));
    return out;
  };
  run.set_state(round_in(setup.xm_prev), round_in(setup.u_prev));
  const std::vector<T> r = round_in(setup.reference);
  vector<double> xm = setup.xm0;
  for (int k = 0; k < setup.steps; ++k) {
    const std::vector<T> xm_t = round_in(xm);
    std::vector<T> dx; // what the step stores as xm(k) - xm(k-1)
    for (std::size_t i = 0; i < xm_t.size(); ++i) dx.push_back(xm_t[i] - run.xm_prev()[i]);
    const std::vector<T> u_prev = run.u_prev();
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
      u(static_cast<Eigen::Index>(j)) = scalar_traits<T>::to_double(run.u()[j]);
    xm = (plant.Am * xm + plant.Bm * u).eval();
  }
}

rational eigen_floor(const rmatrix& E) {
  Eigen::MatrixXd e(E.rows, E.cols);
  for (int i = 0; i < E.rows; ++i)
    for (int j = 0; j < E.cols; ++j) e(i, j) = to_double(E(i, j));
  const double lo = smallest_eigenvalue(e);
  rational mu = round_down(rational(lo * (1 - 1e-9)), 64);
  while (mu > 0 && !eigen_lower_bound(E, mu)) mu /= 2;
  return mu;
}

// Rounded data that are no step: a diagonal of the dual Hessian, or its reciprocal, rounded to
// zero or below (the step divides by it, or multiplies by a reciprocal of the wrong sign).
class unrunnable_step : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

void require_runnable(const step_data& d) {
  for (int i = 0; i < d.m; ++i) {
    if (!(d.Tdual(i, i) > 0))
      throw unrunnable_step("the rounded data are no step: the dual Hessian's diagonal entry " +
                            std::to_string(i + 1) + " rounds to " + to_string(d.Tdual(i, i)) +
                            ", and the step divides by it");
    if (!(d.inv_diag(i, 0) > 0))
      throw unrunnable_step("the rounded data are no step: the reciprocal of the dual Hessian's "
                            "diagonal entry " +
                            std::to_string(i + 1) + " rounds to " + to_string(d.inv_diag(i, 0)));
  }
}

// The certificate in T (qvalue: within the format's scope), with its evidence.
template <class T>
void certify_in(certify_result& res, const controller_offline& off, const scenario& sc,
                const qformat_exact& e, const certify_options& o) {
  const controller_data<T> cd = make_controller_data<T>(off);
  res.data = collect_from(off, sc, e, cd);
  require_runnable(res.data);
  res.bounds = bounds_of(res.data);
  res.mu = eigen_floor(res.data.E);
  recorder rec(cd.solver.dims);
  sample_envelope(res, cd, rec, o);
  closed_loop(res, cd, sc, rec);
  observed_bounds{res.bounds}.compare(res, rec);
}

// Why the core refused to round the offline data into the format, as `qmpc check` says it.
unfit_step unfit_step_from(const format_range_error& err, const scalar_spec& spec) {
  const unfit_data u = qmpc::unfit_from(err, spec);
  return {u.sentence(), u};
}

} // namespace

void require_certifiable(const scenario& sc, const qformat_exact& f) {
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
  // a binary format's rounding bounds hold for a bounded budget only
  const plant_model& m = pb.model;
  const std::optional<std::int64_t> most = largest_budget(
      f, static_cast<int>(constraint_row_count(pb) + m.states() + 2 * m.outputs() + m.inputs()));
  if (most && pb.solver.max_sweeps > *most)
    throw setup_error("solver.max_sweeps",
                      "expected at most " + std::to_string(*most) +
                          " sweeps for a certificate in " + f.name() +
                          " (beyond, the budget's updates times " + f.name() +
                          "'s unit roundoff reach 1/2, where its rounding bounds fail), found " +
                          std::to_string(pb.solver.max_sweeps));
}

qformat_exact exact_format(const qformat& f) { return exact_format_of(f); }

std::optional<qformat_exact> exact_format(const scalar_spec& s) {
  switch (s.kind) {
  case scalar_spec::family::fixed: return exact_format_of(s.format);
  case scalar_spec::family::f64: return qformat_exact::binary_format(53, 1023);
  case scalar_spec::family::f32: return qformat_exact::binary_format(24, 127);
  case scalar_spec::family::f16:
  case scalar_spec::family::bf16:
  case scalar_spec::family::mp50: break;
  }
  return std::nullopt;
}

step_data collect(const scenario& sc, const qformat& f) {
  scalar_spec s;
  s.kind = scalar_spec::family::fixed;
  s.format = f;
  return collect(sc, s);
}

step_data collect(const scenario& sc, const scalar_spec& s) {
  const std::optional<qformat_exact> e = exact_format(s);
  if (!e) throw setup_error("scalar", certifiable_scalars);
  require_certifiable(sc, *e);
  const controller_offline off = prepare_controller(sc.problem);
  if (s.kind == scalar_spec::family::f64)
    return collect_from(off, sc, *e, make_controller_data<double>(off));
  if (s.kind == scalar_spec::family::f32)
    return collect_from(off, sc, *e, make_controller_data<float>(off));
  const qformat_context ctx(s.format);
  const qformat_scope scope(ctx);
  const controller_data<qvalue> cd = make_controller_data<qvalue>(off);
  return collect_from(off, sc, *e, cd);
}

certify_result certify(const scenario& sc, const qformat& f, const certify_options& o) {
  scalar_spec s;
  s.kind = scalar_spec::family::fixed;
  s.format = f;
  return certify(sc, s, o);
}

certify_result certify(const scenario& sc, const scalar_spec& s, const certify_options& o) {
  const std::optional<qformat_exact> e = exact_format(s);
  if (!e) throw setup_error("scalar", certifiable_scalars);
  require_certifiable(sc, *e);
  const controller_offline off = prepare_controller(sc.problem);
  certify_result res;
  try {
    if (s.kind == scalar_spec::family::f64) {
      certify_in<double>(res, off, sc, *e, o);
    } else if (s.kind == scalar_spec::family::f32) {
      certify_in<float>(res, off, sc, *e, o);
    } else {
      const qformat_context ctx(s.format);
      const qformat_scope scope(ctx);
      certify_in<qvalue>(res, off, sc, *e, o);
    }
  } catch (const format_range_error& err) { // the core refuses to round the offline data
    res = certify_result{};
    res.unfit = unfit_step_from(err, s);
  } catch (const unrunnable_step& err) {
    res = certify_result{};
    res.unfit = unfit_step{err.what(), std::nullopt};
  }
  res.scenario = sc.name;
  res.format = *e;
  if (o.word && s.kind == scalar_spec::family::fixed) {
    const qformat& f = s.format;
    for (int i = 0; i <= *o.word - 2; ++i) {
      qformat g = f;
      g.integer_bits = i;
      g.fraction_bits = *o.word - 1 - i;
      certify_result::format_verdict v{g.name(), false, {}};
      try {
        const qformat_context ctx(g);
        const qformat_scope scope(ctx);
        const controller_data<qvalue> cd = make_controller_data<qvalue>(off);
        const step_data d = collect_from(off, sc, exact_format_of(g), cd);
        require_runnable(d);
        const derivation r = bounds_of(d);
        v.proven = r.overflow_free;
        v.why = r.first_failure;
      } catch (const format_range_error& err) {
        scalar_spec split = s;
        split.format = g;
        v.why = unfit_step_from(err, split).message;
      } catch (const unrunnable_step& err) {
        v.why = err.what();
      }
      if (v.proven && !res.smallest) res.smallest = v.name;
      res.word.push_back(std::move(v));
    }
  }
  return res;
}

range_summary certified_ranges(const scenario& sc, const qformat& f) {
  scalar_spec s;
  s.kind = scalar_spec::family::fixed;
  s.format = f;
  return certified_ranges(sc, s);
}

certify_options range_summary_options() {
  certify_options o;
  o.samples = 64;
  o.corners = false;
  return o;
}

std::optional<certificate_verdict> parse_certificate_verdict(const std::string& word) {
  for (const certificate_verdict v : certificate_verdicts)
    if (word == to_string(v)) return v;
  return std::nullopt;
}

std::uint64_t sampled_inputs(const scenario& sc, const certify_options& o) {
  const plant_model& m = sc.problem.model;
  const Eigen::Index entries = 2 * m.states() + m.outputs() + m.inputs();
  const std::uint64_t corners =
      o.corners && entries <= max_corner_entries ? std::uint64_t{1} << entries : 0;
  return corners + static_cast<std::uint64_t>(std::max(o.samples, 0));
}

range_summary certified_ranges(const scenario& sc, const scalar_spec& s) {
  const certify_result r = certify(sc, s, range_summary_options());
  range_summary out;
  out.verdict = r.verdict();
  out.first_failure = r.why();
  out.classes = r.tight;
  return out;
}

namespace {
nlohmann::json word_json(const certify_result& r) {
  nlohmann::json w = nlohmann::json::array();
  for (const auto& v : r.word)
    w.push_back({{"format", v.name}, {"proven", v.proven}, {"why", v.why}});
  return {{"formats", std::move(w)},
          {"smallest_proven", r.smallest ? nlohmann::json(*r.smallest) : nlohmann::json()}};
}
} // namespace

nlohmann::json certify_json(const certify_result& r) {
  if (!r.unfit) return certificate_json(r);
  // the value as `qmpc check --json` gives it, or the reason alone
  nlohmann::json unfit = r.unfit->value ? unfit_json<nlohmann::json>(*r.unfit->value)
                                        : nlohmann::json{{"message", r.unfit->message}};
  nlohmann::json j = {{"scenario", r.scenario},
                      {"format", format_json(r.format)},
                      {"unfit", std::move(unfit)},
                      {"verdict", {{"overflow_free", false}, {"first_failure", r.unfit->message}}}};
  if (!r.word.empty()) j["word"] = word_json(r);
  return j;
}

nlohmann::json certificate_json(const certify_result& r) {
  if (r.unfit) throw std::logic_error("no certificate of a step that cannot be run in its format");
  nlohmann::json j = to_json(r.data, r.bounds);
  const qformat_exact& f = r.data.format;
  const auto raws = [&](const std::vector<rational>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const rational& x : v) a.push_back(raw_json(f, x));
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
  if (!r.word.empty()) j["word"] = word_json(r);
  return j;
}

namespace {
void word_text(std::ostream& o, const certify_result& r) {
  if (r.word.empty()) return;
  o << "\nsplits of the " << (r.word.size() + 1) << "-bit word: ";
  for (const auto& v : r.word) o << v.name << (v.proven ? " proven" : " -") << "  ";
  o << "\nsmallest proven: " << (r.smallest ? *r.smallest : std::string("none")) << "\n";
}
} // namespace

std::string certify_text(const certify_result& r) {
  std::ostringstream o;
  if (r.unfit) {
    o << "certificate of one controller step of " << r.scenario << " in " << r.format.name()
      << ": none, the step cannot be run in it\n";
    o << "verdict: " << to_string(r.verdict()) << ": " << r.unfit->message << "\n";
    word_text(o, r);
    return o.str();
  }
  const qformat_exact& f = r.data.format;
  o << "certificate of one controller step of " << r.data.scenario << " in " << f.name()
    << " over the scenario's envelope (" << r.data.max_sweeps << " sweeps, m = " << r.data.m
    << " rows)\n";
  o << "verdict: " << to_string(r.verdict())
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
  if (f.binary())
    o << "assumes IEEE 754 arithmetic on the target: round to nearest even, gradual underflow (no "
         "flush-to-zero), no excess precision\n";
  if (f.binary())
    o << "\nquantity          bound |v|   observed |v|   bound/observed   (" << f.name()
      << " overflows beyond " << to_double(f.highest()) << ")\n";
  else
    o << "\nquantity          bound |v|   observed |v|   bound/observed   integer bits needed ("
      << f.name() << " has " << f.integer_bits << ")\n";
  for (const tightness& t : r.tight) {
    int bits = 0;
    for (const quantity_bound& b : r.bounds.bounds)
      if (b.quantity == t.quantity)
        bits = std::max(bits, f.integer_bits_needed(b.value.lo, b.value.hi));
    char line[200];
    const std::string need = f.binary() ? std::string() : std::to_string(bits);
    if (t.observed > 0)
      std::snprintf(line, sizeof line, "%-16s %12.6g %14.6g %16.3g   %s\n", t.quantity.c_str(),
                    t.bound, t.observed, t.ratio(), need.c_str());
    else
      std::snprintf(line, sizeof line, "%-16s %12.6g %14s %16s   %s\n", t.quantity.c_str(), t.bound,
                    "(not traced)", "-", need.c_str());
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
  word_text(o, r);
  return o.str();
}

} // namespace qmpc::proofs
