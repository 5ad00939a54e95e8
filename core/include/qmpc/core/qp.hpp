#pragma once
// The QP (2.5.45): min 1/2 dU' E dU + dU' F subject to M dU <= gamma, with
//   E = 2 (H' Q H + W),  F = -2 H' Q (Rs - P x) = Fx x + Fr r,
// W the input-rate weights repeated over the control horizon, Rs = [I; ...; I] r (2.5.42) and
// Q the output weights (identity in the seed).

#include <qmpc/core/constraints.hpp>
#include <qmpc/core/model.hpp>
#include <qmpc/core/prediction.hpp>

#include <Eigen/Cholesky>

#include <string>

namespace qmpc {

/// Everything that depends only on model, weights and constraints.
template <class S>
struct qp_structure {
  augmented_model<S> model;
  prediction_matrices<S> prediction;
  constraint_rows<S> constraints;
  matrix<S> E;  // (N_c p) x (N_c p), (2.5.45)
  matrix<S> Fx; // (N_c p) x (n+q): F's gain on x(k)
  matrix<S> Fr; // (N_c p) x q: F's gain on r(k)
  Eigen::Index inputs = 0;
  Eigen::Index outputs = 0;
  int Np = 0;
  int Nc = 0;
  [[nodiscard]] Eigen::Index variables() const { return E.rows(); }
};

/// One QP at a given state: what a solver sees.
template <class S>
struct qp_instance {
  matrix<S> E;
  vector<S> F;
  matrix<S> M;
  vector<S> gamma;
};

template <class S>
qp_structure<S> build_qp(const mpc_problem& pb) {
  validate(pb);
  qp_structure<S> s;
  s.inputs = pb.model.inputs();
  s.outputs = pb.model.outputs();
  s.Np = pb.prediction_horizon;
  s.Nc = pb.control_horizon;
  s.model = augment<S>(pb.model);
  s.prediction = predict<S>(s.model, s.Np, s.Nc);
  s.constraints = build_constraints<S>(pb.limits, s.prediction, s.inputs, s.Nc);
  const Eigen::Index q = s.outputs;
  const Eigen::Index nu = s.Nc * s.inputs;
  vector<S> qdiag(s.Np * q);
  vector<S> wdiag(nu);
  for (int i = 0; i < s.Np; ++i)
    for (Eigen::Index j = 0; j < q; ++j)
      qdiag(i * q + j) = pb.output_weight ? S((*pb.output_weight)(j)) : S(1);
  for (int k = 0; k < s.Nc; ++k)
    for (Eigen::Index j = 0; j < s.inputs; ++j)
      wdiag(k * s.inputs + j) = S(pb.input_rate_weight(j));
  const matrix<S>& H = s.prediction.H;
  const matrix<S> HtQ = H.transpose() * qdiag.asDiagonal();
  s.E = S(2) * (HtQ * H);
  s.E.diagonal() += S(2) * wdiag;
  s.Fx = S(2) * (HtQ * s.prediction.P);
  matrix<S> Rbar = matrix<S>::Zero(s.Np * q, q); // Rs = Rbar r(k)
  for (int i = 0; i < s.Np; ++i) Rbar.middleRows(i * q, q) = matrix<S>::Identity(q, q);
  s.Fr = S(-2) * (HtQ * Rbar);
  return s;
}

/// The state's part of the QP, F and gamma, into `out` (whose E and M are the structure's): a
/// caller that solves many states keeps one instance instead of copying E and M each time.
template <class S>
void refresh_instance(qp_instance<S>& out, const qp_structure<S>& s, const vector<S>& x,
                      const vector<S>& r, const vector<S>& u_prev) {
  out.F = s.Fx * x + s.Fr * r;
  out.gamma = s.constraints.gamma(u_prev, x);
}

template <class S>
qp_instance<S> instantiate(const qp_structure<S>& s, const vector<S>& x, const vector<S>& r,
                           const vector<S>& u_prev) {
  qp_instance<S> out{s.E, {}, s.constraints.M, {}};
  refresh_instance(out, s, x, r, u_prev);
  return out;
}

/// The data are doubles: a Hessian whose reciprocal condition number is below this is singular
/// to the precision of the data, whatever the working precision.
inline constexpr double hessian_rcond_limit = 1e-14;

/// Throws setup_error("E", ...) unless the factorised Hessian is positive definite and not
/// singular to the precision of the data.
template <class S>
void require_well_posed(const Eigen::LLT<matrix<S>>& llt) {
  if (llt.info() != Eigen::Success)
    throw setup_error("E", "the Hessian 2(H'H + W) is not positive definite");
  const double rc = static_cast<double>(llt.rcond());
  if (!(rc >= hessian_rcond_limit))
    throw setup_error("E", "the Hessian 2(H'H + W) is singular to the precision of the data "
                           "(reciprocal condition number " +
                               std::to_string(rc) + ", below 1e-14)");
}

/// The smallest eigenvalue of a symmetric matrix in double (E's: the certifier's starting guess
/// for a proven lower bound, the bound on a converged answer's distance from the optimum).
/// Compiled once, in core/src/reference.cpp (the solver is a heavy instantiation).
double smallest_eigenvalue(const matrix<double>& symmetric);

// Compiled once, in core/src/reference.cpp: the 50-digit instantiations are heavy.
extern template qp_structure<reference> build_qp<reference>(const mpc_problem&);
extern template qp_instance<reference> instantiate<reference>(const qp_structure<reference>&,
                                                              const vector<reference>&,
                                                              const vector<reference>&,
                                                              const vector<reference>&);

} // namespace qmpc
