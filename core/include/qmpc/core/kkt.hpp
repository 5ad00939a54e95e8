#pragma once
// KKT residuals of a computed (dU, lambda) on a QP (2.5.47-2.5.52), evaluated in the QP's
// scalar type (use the reference QP to judge any representation).

#include <qmpc/core/qp.hpp>
#include <qmpc/numerics/error_metrics.hpp>

namespace qmpc {

template <class S>
struct kkt_residuals {
  S stationarity;     ///< || E dU + F + M' lambda ||_inf
  S primal_violation; ///< max (M dU - gamma)^+
  S dual_violation;   ///< max (-lambda)^+
  S complementarity;  ///< max | lambda_i (M dU - gamma)_i |
};

template <class S>
kkt_residuals<S> kkt(const qp_instance<S>& qp, const vector<S>& dU, const vector<S>& lambda) {
  const vector<S> grad = qp.E * dU + qp.F + qp.M.transpose() * lambda;
  const vector<S> slack = qp.M * dU - qp.gamma;
  kkt_residuals<S> r{S(0), S(0), S(0), S(0)};
  // a residual that is not a number (from an answer that is not finite) stays one: it is
  // reported, never passed over as 0
  const auto raise = [](S& worst, const S& v) { worst = max_keeping_nan(worst, v); };
  for (Eigen::Index i = 0; i < grad.size(); ++i)
    raise(r.stationarity, grad(i) < S(0) ? S(-grad(i)) : grad(i));
  for (Eigen::Index i = 0; i < slack.size(); ++i) {
    raise(r.primal_violation, slack(i) < S(0) ? S(0) : slack(i));
    raise(r.dual_violation, lambda(i) > S(0) ? S(0) : S(-lambda(i)));
    const S c = lambda(i) * slack(i);
    raise(r.complementarity, c < S(0) ? S(-c) : c);
  }
  return r;
}

// Compiled once, in core/src/reference.cpp.
extern template kkt_residuals<reference>
kkt<reference>(const qp_instance<reference>&, const vector<reference>&, const vector<reference>&);

} // namespace qmpc
