#pragma once
// The receding-horizon controller in T (apply the first move of dU), and the closed loop in
// which the plant runs in double or the reference type while the controller runs in T.

#include <qmpc/core/hildreth.hpp>
#include <qmpc/numerics/fixed_events.hpp>

#include <vector>

namespace qmpc {

/// What a controller in T needs: the offline Hildreth data and what maps the measured plant
/// state to the augmented state, plus the limits for the (optional) projection.
template <class T>
struct controller_data {
  hildreth_data<T> solver;
  matrix<T> Cm;           // q x n
  vector<T> du_lo, du_hi; // p, the rate limits (lowest/highest of T where absent)
  vector<T> u_lo, u_hi;   // p, the input limits
  controller_options options;
};

/// Offline: builds the exact QP structure in reference precision and rounds it into T.
template <scalar T>
controller_data<T> make_controller_data(const mpc_problem& pb) {
  require_controllable(pb.model);
  const qp_structure<reference> s = build_qp<reference>(pb);
  controller_data<T> c{make_hildreth_data<T>(s, pb.solver), {}, {}, {}, {}, {}, pb.options};
  c.Cm = round_into<T>(pb.model.Cm.cast<reference>(), "model.C");
  const Eigen::Index p = pb.model.inputs();
  const auto limit = [&](const std::optional<vector<double>>& v, double fallback) {
    vector<T> out(p);
    for (Eigen::Index j = 0; j < p; ++j)
      out(j) = scalar_traits<T>::from_double(v ? (*v)(j) : fallback);
    return out;
  };
  const double lo = scalar_traits<T>::lowest();
  const double hi = scalar_traits<T>::highest();
  c.du_lo = limit(pb.limits.du_min, lo);
  c.du_hi = limit(pb.limits.du_max, hi);
  c.u_lo = limit(pb.limits.u_min, lo);
  c.u_hi = limit(pb.limits.u_max, hi);
  return c;
}

/// One controller step's outcome (all in T).
template <class T>
struct controller_step {
  hildreth_status status;
  int sweeps;
  T last_dlambda2;
  T projection_distance; ///< max |applied du - computed du| (0 unless projection is on)
};

/// Receding horizon: at each sample, solve the QP at x(k) and apply u(k) = u(k-1) + du(k).
template <scalar T>
class mpc_controller {
public:
  mpc_controller(controller_data<T> data, vector<T> xm_prev, vector<T> u_prev)
      : d_(std::move(data)), ws_(d_.solver), xm_prev_(std::move(xm_prev)),
        u_prev_(std::move(u_prev)), x_(d_.Cm.cols() + d_.Cm.rows()), u_(u_prev_.size()),
        du_(u_prev_.size()) {}

  /// Measured plant state xm(k) and reference r(k) -> the input u(k) to apply. No allocation.
  controller_step<T> step(const vector<T>& xm, const vector<T>& r) {
    const Eigen::Index n = d_.Cm.cols();
    const Eigen::Index q = d_.Cm.rows();
    const Eigen::Index p = u_prev_.size();
    using tr = scalar_traits<T>;
    for (Eigen::Index i = 0; i < n; ++i) { // x = [xm(k) - xm(k-1); Cm xm(k)], (2.5.11)
      x_(i) = xm(i) - xm_prev_(i);
      tr::observe("x", x_(i));
    }
    for (Eigen::Index i = 0; i < q; ++i) {
      x_(n + i) = dot<T>(d_.Cm.row(i), xm);
      tr::observe("x", x_(n + i));
    }
    const hildreth_status status =
        hildreth_online(d_.solver, ws_, x_, r, u_prev_, d_.options.warm_start);
    T moved = T(0);
    for (Eigen::Index j = 0; j < p; ++j) {
      T du = ws_.dU(j); // the first move of dU
      if (d_.options.project_applied_move) {
        const T computed = du;
        du = clamp(du, d_.du_lo(j), d_.du_hi(j));
        du = clamp(u_prev_(j) + du, d_.u_lo(j), d_.u_hi(j)) - u_prev_(j);
        const T dist = computed > du ? computed - du : du - computed;
        if (moved < dist) moved = dist;
      }
      du_(j) = du;
      u_(j) = u_prev_(j) + du;
      tr::observe("u", u_(j));
    }
    xm_prev_ = xm;
    u_prev_ = u_;
    return {status, ws_.sweeps, ws_.last_dlambda2, moved};
  }

  [[nodiscard]] const vector<T>& applied_input() const { return u_; }
  [[nodiscard]] const vector<T>& applied_move() const { return du_; }
  [[nodiscard]] const hildreth_workspace<T>& workspace() const { return ws_; }
  [[nodiscard]] const controller_data<T>& data() const { return d_; }

private:
  static T clamp(const T& v, const T& lo, const T& hi) { return v < lo ? lo : (hi < v ? hi : v); }

  controller_data<T> d_;
  hildreth_workspace<T> ws_;
  vector<T> xm_prev_;
  vector<T> u_prev_;
  vector<T> x_;
  vector<T> u_;
  vector<T> du_;
};

/// Initial conditions and reference of a closed-loop run (plain double data).
struct closed_loop_setup {
  vector<double> xm0;       ///< plant state at k = 0
  vector<double> xm_prev;   ///< plant state at k = -1
  vector<double> u_prev;    ///< u(-1)
  vector<double> reference; ///< r, held over the run
  int steps = 100;
  std::optional<plant_model> plant; ///< the true plant if it differs from the model
};

/// One sample of a closed-loop run, in double (plant values exact in the plant type first).
struct closed_loop_sample {
  vector<double> y;  ///< plant output y(k)
  vector<double> u;  ///< applied u(k)
  vector<double> du; ///< applied du(k)
  vector<double> dU; ///< the whole computed move sequence
  vector<double> lambda;
  hildreth_status status = hildreth_status::unconstrained_optimal;
  int sweeps = 0;
  double last_dlambda2 = 0;
  double projection_distance = 0;
  fixed_event_counts events; ///< fixed-point events during this controller step
};

/// What a closed-loop run shows of each step, for metrics computed outside the loop.
template <class T, class P>
struct loop_step {
  int k;
  const vector<P>& xm;           ///< plant state at k
  const vector<P>& xm_prev;      ///< plant state at k - 1
  const vector<P>& y;            ///< plant output at k
  const vector<T>& u_prev;       ///< the controller's u(k-1), before the step
  const mpc_controller<T>& ctrl; ///< after the step: workspace, applied input and move
  const controller_step<T>& result;
  const fixed_event_counts& events; ///< fixed-point events during the controller step
};

/// Closed loop: the plant in P (double or reference) and the controller in T. on_step sees
/// every step.
template <scalar T, scalar P, class OnStep>
void run_closed_loop(const mpc_problem& pb, const closed_loop_setup& setup, OnStep&& on_step) {
  const plant_model& plant = setup.plant ? *setup.plant : pb.model;
  const matrix<P> Ap = matrix_cast<P>(plant.Am);
  const matrix<P> Bp = matrix_cast<P>(plant.Bm);
  const matrix<P> Cp = matrix_cast<P>(plant.Cm);
  vector<P> xm = matrix_cast<P>(setup.xm0);
  vector<P> xm_prev = matrix_cast<P>(setup.xm_prev);
  mpc_controller<T> ctrl(make_controller_data<T>(pb), matrix_cast<T>(setup.xm_prev),
                         matrix_cast<T>(setup.u_prev));
  const vector<T> r = matrix_cast<T>(setup.reference);
  vector<T> xm_t(xm.size());
  vector<T> u_prev = matrix_cast<T>(setup.u_prev);
  for (int k = 0; k < setup.steps; ++k) {
    for (Eigen::Index i = 0; i < xm.size(); ++i) xm_t(i) = scalar_cast<T, P>(xm(i));
    const vector<P> y = Cp * xm;
    const fixed_event_scope scope;
    const controller_step<T> st = ctrl.step(xm_t, r);
    const fixed_event_counts events = scope.counts();
    on_step(loop_step<T, P>{k, xm, xm_prev, y, u_prev, ctrl, st, events});
    u_prev = ctrl.applied_input();
    const vector<P> u_p = matrix_cast<P>(ctrl.applied_input());
    xm_prev = xm;
    xm = (Ap * xm + Bp * u_p).eval();
  }
}

/// Closed loop with every step recorded in double.
template <scalar T, scalar P = double>
std::vector<closed_loop_sample> simulate(const mpc_problem& pb, const closed_loop_setup& setup) {
  std::vector<closed_loop_sample> out;
  out.reserve(static_cast<std::size_t>(setup.steps));
  run_closed_loop<T, P>(pb, setup, [&](const loop_step<T, P>& st) {
    closed_loop_sample s;
    s.y = matrix_cast<double>(st.y);
    s.u = matrix_cast<double>(st.ctrl.applied_input());
    s.du = matrix_cast<double>(st.ctrl.applied_move());
    s.dU = matrix_cast<double>(st.ctrl.workspace().dU);
    s.lambda = matrix_cast<double>(st.ctrl.workspace().lambda);
    s.status = st.result.status;
    s.sweeps = st.result.sweeps;
    s.last_dlambda2 = scalar_traits<T>::to_double(st.result.last_dlambda2);
    s.projection_distance = scalar_traits<T>::to_double(st.result.projection_distance);
    s.events = st.events;
    out.push_back(std::move(s));
  });
  return out;
}

} // namespace qmpc
