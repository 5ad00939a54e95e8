#pragma once
// The receding-horizon controller step in T: measured plant state xm(k) and reference r(k) in,
// the input u(k) = u(k-1) + du(k) out, du(k) the first move of dU. Portable, like the Hildreth
// step it calls: no allocation, no exceptions, no I/O; diagnostics through the trace policy.

#include <qmpc/core/hildreth_step.hpp>

namespace qmpc {

/// The offline data of a controller: the solver's and what maps the plant state to the
/// augmented state, plus the limits for the (optional) projection of the applied move.
template <class T>
struct controller_view {
  hildreth_view<T> solver;
  const T* Cm;               // q x n
  const T* du_lo;            // p, the rate limits (lowest/highest of T where absent)
  const T* du_hi;            // p
  const T* u_lo;             // p, the input limits
  const T* u_hi;             // p
  bool warm_start;           ///< option: start the sweeps from the previous step's lambda
  bool project_applied_move; ///< option: clip the applied move to the u and du limits
  /// option (with warm_start): m entries, the row whose previous lambda row i starts from (the
  /// same limit one move or prediction step later: the horizon shifted by one sample), -1 for
  /// zero; null: the previous lambda as it is
  const int* shift_from;
};

/// The controller's state and buffers.
template <class T>
struct controller_buffers {
  hildreth_buffers<T> solver;
  T* x;       // n + q: augmented state
  T* xm_prev; // n: the plant state one sample earlier
  T* u_prev;  // p: u(k-1)
  T* u;       // p: the applied input u(k)
  T* du;      // p: the applied move du(k)
};

template <class T>
struct controller_outcome {
  hildreth_status status;
  int sweeps;
  T last_dlambda2;
  T projection_distance;   ///< max |applied du - computed du| (0 unless projection is on)
  bool polished;           ///< polish: the answer is the polished KKT point
  int computed_sweeps = 0; ///< the sweeps computed (hildreth_outcome::computed_sweeps)
};

template <class T, class Trace, step_rows Rows = step_rows::any>
controller_outcome<T> controller_step(const controller_view<T>& d, const controller_buffers<T>& b,
                                      const T* xm, const T* r, Trace& trace) {
  const int n = d.solver.dims.n;
  const int q = d.solver.dims.q;
  const int p = d.solver.dims.p;
  // x = [xm(k) - xm(k-1); Cm xm(k)], (2.5.11)
  for (int i = 0; i < n; ++i) {
    b.x[i] = xm[i] - b.xm_prev[i];
    trace.value(quantity::x, b.x[i]);
  }
  for (int i = 0; i < q; ++i) {
    b.x[n + i] = dot(d.Cm + i * n, xm, n);
    trace.value(quantity::x, b.x[n + i]);
  }
  if (d.warm_start && d.shift_from != nullptr) {
    // in place: every source row lies after the row it moves to
    T* const lambda = b.solver.lambda;
    for (int i = 0; i < d.solver.dims.m; ++i)
      lambda[i] = d.shift_from[i] >= 0 ? lambda[d.shift_from[i]] : T(0);
  }
  const hildreth_outcome<T> h =
      hildreth_step<T, Trace, Rows>(d.solver, b.solver, b.x, r, b.u_prev, d.warm_start, trace);
  const auto clamp = [](const T& v, const T& lo, const T& hi) {
    return v < lo ? lo : (hi < v ? hi : v);
  };
  T moved = T(0);
  for (int j = 0; j < p; ++j) {
    T du = b.solver.dU[j]; // the first move of dU: the receding horizon
    if (d.project_applied_move) {
      const T computed = du;
      du = clamp(du, d.du_lo[j], d.du_hi[j]);
      du = clamp(b.u_prev[j] + du, d.u_lo[j], d.u_hi[j]) - b.u_prev[j];
      const T dist = du < computed ? computed - du : du - computed;
      if (moved < dist) moved = dist;
    }
    b.du[j] = du;
    b.u[j] = b.u_prev[j] + du;
    trace.value(quantity::u, b.u[j]);
  }
  for (int i = 0; i < n; ++i) b.xm_prev[i] = xm[i];
  for (int j = 0; j < p; ++j) b.u_prev[j] = b.u[j];
  return {h.status, h.sweeps, h.last_dlambda2, moved, h.polished, h.computed_sweeps};
}

/// The step without diagnostics: what a target runs (step_rows::seed_only: without the
/// two-sided rows' code, for data without them).
template <class T, step_rows Rows = step_rows::any>
controller_outcome<T> controller_step(const controller_view<T>& d, const controller_buffers<T>& b,
                                      const T* xm, const T* r) {
  no_trace none;
  return controller_step<T, no_trace, Rows>(d, b, xm, r, none);
}

} // namespace qmpc
