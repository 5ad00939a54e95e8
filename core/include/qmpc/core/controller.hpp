#pragma once
// Host side of the receding-horizon controller (controller_step.hpp): its offline data rounded
// into T, an owning controller, and the closed loop in which the plant runs in double or the
// reference type while the controller runs in T.

#include <qmpc/core/closed_loop.hpp>
#include <qmpc/core/controller_step.hpp>
#include <qmpc/core/hildreth.hpp>
#include <qmpc/numerics/fixed_events.hpp>

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

namespace qmpc {

/// Everything a controller in any T is rounded from, computed once in reference precision:
/// the Hildreth matrices, the output map and the limits.
struct controller_offline {
  qp_structure<reference> qp; ///< the QP's structure, exact
  hildreth_matrices solver;
  matrix<reference> Cm; // q x n
  constraint_limits limits;
  solver_settings settings;
  controller_options options;
};

/// Checks controllability (unless told not to: a single QP needs none), builds the QP and the
/// offline matrices in reference precision. Throws setup_error naming what is wrong. Compiled
/// once (core/src).
controller_offline prepare_controller(const mpc_problem& pb, bool check_controllability = true);

/// The offline data of a controller in T, owned; view() is what the step reads.
template <class T>
struct controller_data {
  hildreth_data<T> solver;
  std::vector<T> Cm;           // q x n
  std::vector<T> du_lo, du_hi; // p, the rate limits (lowest/highest of T where absent)
  std::vector<T> u_lo, u_hi;   // p, the input limits
  controller_options options;
  std::vector<int> shift_from; ///< m entries with options.shift_warm_start, else empty

  [[nodiscard]] controller_view<T> view() const {
    return {solver.view(),
            Cm.data(),
            du_lo.data(),
            du_hi.data(),
            u_lo.data(),
            u_hi.data(),
            options.warm_start,
            options.project_applied_move,
            shift_from.empty() ? nullptr : shift_from.data()};
  }
};

/// Rounds the offline data into T; throws format_range_error when T cannot hold a value.
template <scalar T>
controller_data<T> make_controller_data(const controller_offline& off) {
  controller_data<T> c{
      make_hildreth_data<T>(off.solver, off.settings), {}, {}, {}, {}, {}, off.options, {}};
  c.Cm = round_into<T>(off.Cm, "model.C");
  const int p = off.solver.dims.p;
  // where a limit is absent, the type's own extremes, exactly and without an event: a Q format's
  // lowest value is a power of two, but its highest one rounds up beyond the format in double
  // where the format has more than 53 bits (q31.32: 2^31 - 2^-32 is 2^31), and converting that
  // would count a saturation no step made
  const T lo = scalar_traits<T>::from_double(scalar_traits<T>::lowest());
  const T hi = [] {
    if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point && accumulator_width_known<T>)
      return scalar_traits<T>::from_raw_clamped(std::numeric_limits<std::int64_t>::max());
    else
      return scalar_traits<T>::from_double(scalar_traits<T>::highest());
  }();
  const auto limit = [&](const std::optional<vector<double>>& v, const T& fallback) {
    std::vector<T> out;
    for (int j = 0; j < p; ++j)
      out.push_back(v ? scalar_traits<T>::from_double((*v)(j)) : fallback);
    return out;
  };
  c.du_lo = limit(off.limits.du_min, lo);
  c.du_hi = limit(off.limits.du_max, hi);
  c.u_lo = limit(off.limits.u_min, lo);
  c.u_hi = limit(off.limits.u_max, hi);
  if (off.options.warm_start && off.options.shift_warm_start)
    c.shift_from = warm_start_shift(off.qp.constraints.labels);
  return c;
}

template <scalar T>
controller_data<T> make_controller_data(const mpc_problem& pb) {
  return make_controller_data<T>(prepare_controller(pb));
}

/// An owning controller in T: its data, its state, its buffers.
template <scalar T>
class mpc_controller {
public:
  mpc_controller(controller_data<T> data, vector<T> xm_prev, vector<T> u_prev)
      : d_(std::move(data)), ws_(d_.solver.dims), x_(vector<T>::Constant(dims().nx(), T{})),
        xm_prev_(std::move(xm_prev)), u_prev_(std::move(u_prev)),
        u_(vector<T>::Constant(u_prev_.size(), T{})), du_(u_) {}

  /// Measured plant state xm(k) and reference r(k) -> the input u(k) to apply. No allocation.
  template <class Trace = no_trace>
  controller_outcome<T> step(const vector<T>& xm, const vector<T>& r, Trace&& trace = {}) {
    const controller_buffers<T> b{ws_.buffers(),  x_.data(), xm_prev_.data(),
                                  u_prev_.data(), u_.data(), du_.data()};
    return controller_step(d_.view(), b, xm.data(), r.data(), trace);
  }

  [[nodiscard]] const step_dims& dims() const { return d_.solver.dims; }
  [[nodiscard]] const vector<T>& applied_input() const { return u_; }
  [[nodiscard]] const vector<T>& applied_move() const { return du_; }
  [[nodiscard]] const hildreth_workspace<T>& workspace() const { return ws_; }
  [[nodiscard]] const controller_data<T>& data() const { return d_; }

private:
  controller_data<T> d_;
  hildreth_workspace<T> ws_;
  vector<T> x_, xm_prev_, u_prev_, u_, du_;
};

/// The closed loop with the plant in P: at each step control(k, xm, xm_prev, y) returns the
/// input u(k) to apply, exactly in P; the plant then moves to xm(k+1) = Am xm + Bm u.
template <scalar P, class Control>
void run_plant_loop(const mpc_problem& pb, const closed_loop_setup& setup, Control&& control) {
  const plant_model& plant = setup.plant ? *setup.plant : pb.model;
  const matrix<P> Ap = matrix_cast<P>(plant.Am);
  const matrix<P> Bp = matrix_cast<P>(plant.Bm);
  const matrix<P> Cp = matrix_cast<P>(plant.Cm);
  vector<P> xm = matrix_cast<P>(setup.xm0);
  vector<P> xm_prev = matrix_cast<P>(setup.xm_prev);
  for (int k = 0; k < setup.steps; ++k) {
    const vector<P> y = Cp * xm;
    const vector<P> u = control(k, xm, xm_prev, y);
    xm_prev = xm;
    xm = (Ap * xm + Bp * u).eval();
  }
}

/// One sample of a closed-loop run, in double.
struct closed_loop_sample {
  vector<double> y;  ///< plant output y(k)
  vector<double> u;  ///< applied u(k)
  vector<double> du; ///< applied du(k)
  vector<double> dU; ///< the whole computed move sequence
  vector<double> lambda;
  hildreth_status status = hildreth_status::unconstrained_optimal;
  int sweeps = 0;
  int computed_sweeps = 0; ///< fewer than sweeps where the step ended repeats (repeats_are_exact)
  double last_dlambda2 = 0;
  double projection_distance = 0;
  fixed_event_counts events; ///< fixed-point events during the controller step (counted types)
};

/// Closed loop with the controller in T and the plant in P, every step recorded in double.
template <scalar T, scalar P = double>
std::vector<closed_loop_sample> simulate(const mpc_problem& pb, const closed_loop_setup& setup) {
  std::vector<closed_loop_sample> out;
  mpc_controller<T> ctrl(make_controller_data<T>(pb), matrix_cast<T>(setup.xm_prev),
                         matrix_cast<T>(setup.u_prev));
  const vector<T> r = matrix_cast<T>(setup.reference);
  run_plant_loop<P>(pb, setup, [&](int, const vector<P>& xm, const vector<P>&, const vector<P>& y) {
    const vector<T> xm_t = matrix_cast<T>(xm);
    const fixed_event_scope events;
    const controller_outcome<T> st = ctrl.step(xm_t, r);
    closed_loop_sample s;
    s.events = events.counts();
    s.y = matrix_cast<double>(y);
    s.u = matrix_cast<double>(ctrl.applied_input());
    s.du = matrix_cast<double>(ctrl.applied_move());
    s.dU = matrix_cast<double>(ctrl.workspace().dU);
    s.lambda = matrix_cast<double>(ctrl.workspace().lambda);
    s.status = st.status;
    s.sweeps = st.sweeps;
    s.computed_sweeps = st.computed_sweeps;
    s.last_dlambda2 = scalar_traits<T>::to_double(st.last_dlambda2);
    s.projection_distance = scalar_traits<T>::to_double(st.projection_distance);
    out.push_back(std::move(s));
    return vector<P>(matrix_cast<P>(ctrl.applied_input()));
  });
  return out;
}

} // namespace qmpc
