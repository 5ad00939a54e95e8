// Fuzz harness 2: the whole controller. The bytes build a problem (dimensions, matrices,
// bounds, state, reference, sweep budget); every representation runs the online step, and the
// invariants are checked:
//  - no crash, no undefined behaviour (the sanitizers watch);
//  - finite outputs in f64 and f32 (the data are bounded, so overflow there is a bug);
//  - a fixed-point result that reports no event stays within half its integer range of the
//    double result of the same procedure (a silent wrap would not);
//  - the status is consistent with the KKT residuals on the exact QP (an unconstrained answer
//    is feasible; a converged double answer is within the bound its tolerance implies);
//  - the divergence `qmpc check` reports is the divergence computed here;
//  - with the polish (a remedy, on one input in four), a polished double answer is feasible to
//    the acceptance test's tolerance and has no negative multiplier;
//  - the step as exported (computing only the moves it applies) applies the same bits.
// Setup errors (uncontrollable model, data outside a format) are typed and fine.

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/model.hpp>
#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/error_metrics.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/verify/check.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <type_traits>
#include <vector>

namespace {

using namespace qmpc;
using R = reference;

class byte_reader {
public:
  byte_reader(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::uint8_t byte() { return i_ < n_ ? d_[i_++] : 0; }
  int in(int lo, int hi) { return lo + byte() % (hi - lo + 1); }
  /// A value in [-scale, scale] on a grid of 255 steps.
  double value(double scale) { return (static_cast<int>(byte()) - 127) * scale / 127.0; }

private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

[[noreturn]] void fail(const char* what, const std::string& scalar) {
  std::fprintf(stderr, "fuzz_controller: %s (%s)\n", what, scalar.c_str());
  std::abort();
}

struct generated {
  mpc_problem pb;
  vector<double> xm, xm_prev;  ///< plant state now and one sample earlier
  vector<double> x, r, u_prev; ///< x = [xm - xm_prev; Cm xm]
};

generated build(byte_reader& in) {
  generated g;
  const int n = in.in(1, 4);
  const int p = in.in(1, 2);
  const int q = in.in(1, 2);
  auto& m = g.pb.model;
  m.Am = matrix<double>(n, n);
  m.Bm = matrix<double>(n, p);
  m.Cm = matrix<double>(q, n);
  for (auto& v : m.Am.reshaped()) v = in.value(1.2);
  for (auto& v : m.Bm.reshaped()) v = in.value(1.0);
  for (auto& v : m.Cm.reshaped()) v = in.value(1.0);
  g.pb.control_horizon = in.in(1, 4);
  g.pb.prediction_horizon = g.pb.control_horizon + in.in(0, 10);
  g.pb.input_rate_weight = vector<double>(p);
  for (auto& v : g.pb.input_rate_weight) v = 0.01 + std::fabs(in.value(2.0));
  const int which = in.byte();
  g.u_prev = vector<double>(p);
  vector<double> du_lo(p), du_hi(p), u_lo(p), u_hi(p);
  for (int j = 0; j < p; ++j) {
    du_lo(j) = -0.01 - std::fabs(in.value(1.0));
    du_hi(j) = 0.01 + std::fabs(in.value(1.0));
    u_lo(j) = -0.01 - std::fabs(in.value(2.0));
    u_hi(j) = 0.01 + std::fabs(in.value(2.0));
    g.u_prev(j) = u_lo(j) + (u_hi(j) - u_lo(j)) * in.byte() / 255.0;
  }
  if (which & 1) g.pb.limits.du_min = du_lo;
  if (which & 2) g.pb.limits.du_max = du_hi;
  if (which & 4) g.pb.limits.u_min = u_lo;
  if (which & 8) g.pb.limits.u_max = u_hi;
  g.pb.solver.max_sweeps = in.in(1, 80);
  g.xm = vector<double>(n);
  g.xm_prev = vector<double>(n);
  for (auto& v : g.xm) v = in.value(3.0);
  for (auto& v : g.xm_prev) v = in.value(3.0);
  g.x = augmented_state<double>(m, g.xm, g.xm_prev);
  g.r = vector<double>(q);
  for (auto& v : g.r) v = in.value(3.0);
  // a remedy, the polish, on one input in four (read last: older corpus entries keep their meaning)
  if (in.byte() % 4 == 1) g.pb.solver.polish_rounds = in.in(1, 20);
  return g;
}

double d(const R& v) { return scalar_traits<R>::to_double(v); }

template <scalar T>
void run_in(const generated& g, const hildreth_matrices& h, const qp_instance<R>& exact,
            const vector<double>& ref_dU) {
  const std::string name(scalar_traits<T>::name());
  hildreth_data<T> data;
  try {
    data = make_hildreth_data<T>(h, g.pb.solver);
  } catch (const format_range_error&) {
    return; // the data do not fit this format: refused, as it should be
  }
  hildreth_workspace<T> ws(data.dims);
  const fixed_event_scope events;
  const hildreth_outcome<T> outcome = hildreth_online(
      data, ws, matrix_cast<T>(g.x), matrix_cast<T>(g.r), matrix_cast<T>(g.u_prev), false);
  const hildreth_status st = outcome.status;
  const vector<double> dU = matrix_cast<double>(ws.dU);
  const bool finite = dU.allFinite() && matrix_cast<double>(ws.lambda).allFinite();
  if (scalar_traits<T>::kind == scalar_kind::binary_float &&
      scalar_traits<T>::precision_bits >= 24 && !finite)
    fail("non-finite output", name);
  if (scalar_traits<T>::kind == scalar_kind::fixed_point && events.counts().total() == 0 &&
      ref_dU.allFinite()) {
    const double half_range = scalar_traits<T>::highest() / 2;
    const double err = (dU - ref_dU).lpNorm<Eigen::Infinity>();
    if (err > half_range) fail("an uncounted fixed-point overflow", name);
  }
  if constexpr (std::is_same_v<T, double>) {
    // a polished answer is a KKT point: feasible to the acceptance test's tolerance
    if (outcome.polished && finite) {
      const kkt_residuals<R> k = kkt(exact, matrix_cast<R>(ws.dU), matrix_cast<R>(ws.lambda));
      const double scale =
          1 + d(max_abs(exact.gamma)) + d(max_abs(vector<R>(exact.M * matrix_cast<R>(ws.dU))));
      if (d(k.primal_violation) > g.pb.solver.kkt_tolerance * (1 + 1e-6) + 1e-9 * scale)
        fail("a polished answer beyond the acceptance test's tolerance", name);
      if (d(k.dual_violation) > 0) fail("a polished answer with a negative multiplier", name);
    }
  }
  if (st == hildreth_status::unconstrained_optimal && finite) {
    const kkt_residuals<R> k = kkt(exact, matrix_cast<R>(ws.dU), matrix_cast<R>(ws.lambda));
    // feasible up to the type's rounding of the check K_i >= 0 (relative to the data's size)
    const double scale =
        1 + d(max_abs(exact.gamma)) + d(max_abs(vector<R>(exact.M * matrix_cast<R>(ws.dU))));
    const double allowed = scalar_traits<T>::kind == scalar_kind::fixed_point
                               ? 4096 * scalar_traits<T>::resolution() * scale
                               : 4096 * scalar_traits<T>::resolution() * scale;
    if (d(k.primal_violation) > allowed) fail("an infeasible answer reported unconstrained", name);
  }
}

} // namespace

namespace {
void check_problem(const generated& g) {
  validate(g.pb);
  // what `qmpc check` reports for this QP, in q15.16; its session prepares, once for everything
  // below, the controllability decision, the QP's structure and the offline matrices
  const scenario sc = make_scenario(g.pb, g.x, g.u_prev, g.r, g.xm, g.xm_prev);
  verify::check_settings settings;
  settings.scalars = {"q15.16"};
  settings.steps = 0;
  settings.sweep_cap = 50;
  const verify::check_session session(sc, settings);
  const controller_offline& off = session.offline();
  const qp_structure<R>& s = off.qp;
  const qp_instance<R> exact =
      instantiate(s, matrix_cast<R>(g.x), matrix_cast<R>(g.r), matrix_cast<R>(g.u_prev));
  const hildreth_matrices& h = off.solver;
  // the same procedure in double: what an uncounted fixed-point overflow would be far from (half
  // a format's range: the double's own rounding is nothing beside it)
  const auto d64 = make_hildreth_data<double>(h, g.pb.solver);
  hildreth_workspace<double> w64(d64.dims);
  const hildreth_outcome<double> o64 = hildreth_online(d64, w64, g.x, g.r, g.u_prev, false);
  const vector<double> ref_dU = w64.dU;
  run_in<double>(g, h, exact, ref_dU);
  run_in<float>(g, h, exact, ref_dU);
  run_in<Eigen::half>(g, h, exact, ref_dU);
  run_in<counted_fixed<15, 16>>(g, h, exact, ref_dU);
  run_in<counted_fixed<7, 24, round_floor>>(g, h, exact, ref_dU);
  run_in<counted_fixed<15, 16, round_nearest, wrap>>(g, h, exact, ref_dU);
  run_in<counted_fixed<31, 32>>(g, h, exact, ref_dU);

  // the converged double answer is within the bound its tolerance implies (see the property
  // tests for the derivation), judged against the exact optimum; a polished one has its own
  // test (run_in)
  if (o64.status == hildreth_status::converged && !o64.polished) {
    const active_set_data<R> ad(exact.E, exact.M);
    const auto opt = solve_active_set(ad, exact.F, exact.gamma, R(1e-30));
    if (opt.status == active_set_status::optimal) {
      R t_inf = 0;
      for (Eigen::Index i = 0; i < ad.T.rows(); ++i)
        t_inf = std::max(t_inf, R(ad.T.row(i).cwiseAbs().sum()));
      const double l1 = w64.lambda.lpNorm<1>() + d(R(opt.lambda.cwiseAbs().sum()));
      const double bound = std::sqrt(l1 * d(t_inf) * std::sqrt(g.pb.solver.tolerance) /
                                     smallest_eigenvalue(matrix_cast<double>(exact.E)));
      const double dist = d(max_abs_diff(matrix_cast<R>(w64.dU), opt.x));
      if (dist > bound * (1 + 1e-6) + 1e-7) fail("a converged answer beyond its bound", "f64");
    }
  }

  // what `qmpc check` reports for this step is what the controller computes here
  using q = fixed<15, 16>;
  const auto ref_data = make_hildreth_data<R>(h, g.pb.solver);
  try {
    const auto rep = session.report({session.check("q15.16")});
    if (rep.representations.at(0).unfit) return; // the data do not fit q15.16: a finding
    const auto& m = rep.representations.at(0).per_step.at(0);
    mpc_controller<q> ctrl(make_controller_data<q>(off), matrix_cast<q>(g.xm_prev),
                           matrix_cast<q>(g.u_prev));
    const auto outcome = ctrl.step(matrix_cast<q>(g.xm), matrix_cast<q>(g.r));
    const vector<R> x_exact =
        augmented_state<R>(g.pb.model, matrix_cast<R>(g.xm), matrix_cast<R>(g.xm_prev));
    hildreth_workspace<R> same(ref_data.dims);
    // the check judges the QP at the input the controller really had: u(k-1) rounded into q15.16
    hildreth_online(ref_data, same, x_exact, matrix_cast<R>(g.r),
                    matrix_cast<R>(matrix_cast<q>(g.u_prev)), false);
    const double div = d(max_abs_diff(matrix_cast<R>(ctrl.workspace().dU), same.dU));
    if (std::fabs(m.divergence_dU - div) > 1e-12 * (1 + div))
      fail("check reports another divergence", "q15.16");
    if (m.sweeps != outcome.sweeps) fail("check reports other sweeps", "q15.16");
    // the exported step computes only the moves it applies (dU_entries = p): the same bits of
    // what it applies and of its multipliers
    controller_data<q> applied_only = make_controller_data<q>(off);
    applied_only.solver.dU_entries = applied_only.solver.dims.p;
    mpc_controller<q> target(std::move(applied_only), matrix_cast<q>(g.xm_prev),
                             matrix_cast<q>(g.u_prev));
    const auto target_outcome = target.step(matrix_cast<q>(g.xm), matrix_cast<q>(g.r));
    const auto raw = [](const vector<q>& v) {
      std::vector<std::int32_t> out;
      for (const q& e : v) out.push_back(e.raw());
      return out;
    };
    const Eigen::Index p = ctrl.applied_input().size();
    if (target_outcome.sweeps != outcome.sweeps || target_outcome.status != outcome.status ||
        raw(target.applied_input()) != raw(ctrl.applied_input()) ||
        raw(target.workspace().lambda) != raw(ctrl.workspace().lambda) ||
        raw(target.workspace().dU.head(p)) != raw(ctrl.workspace().dU.head(p)))
      fail("the step computing the applied moves only differs", "q15.16");
  } catch (const setup_error&) { // refused by the controller's own setup
  }
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  byte_reader in(data, size);
  const generated g = build(in);
  try {
    check_problem(g);
  } catch (const setup_error&) { // typed refusals (uncontrollable, singular E, ...) are fine
  }
  return 0;
}
