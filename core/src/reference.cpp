// What the core computes in reference precision for every representation, compiled once: the
// QP structure, the offline matrices of the online step, the exact reference solver and the
// KKT residuals, and the online step in reference precision, double and float (declared
// `extern template` in their headers; double and float for the programs that ask, see
// hildreth.hpp).

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/kkt.hpp>
#include <qmpc/core/qp.hpp>

#include <Eigen/Eigenvalues>

#include <stdexcept>

namespace qmpc {

double smallest_eigenvalue(const matrix<double>& symmetric) {
  if (symmetric.size() == 0) throw std::invalid_argument("smallest_eigenvalue: an empty matrix");
  return Eigen::SelfAdjointEigenSolver<matrix<double>>(symmetric, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}

using R = reference;

template qp_structure<R> build_qp<R>(const mpc_problem&);
template qp_instance<R> instantiate<R>(const qp_structure<R>&, const vector<R>&, const vector<R>&,
                                       const vector<R>&);
template kkt_residuals<R> kkt<R>(const qp_instance<R>&, const vector<R>&, const vector<R>&);
template struct active_set_data<R>;
QMPC_ONLINE_STEP_INSTANCE(template, R);
QMPC_ONLINE_STEP_INSTANCE(template, double);
QMPC_ONLINE_STEP_INSTANCE(template, float);
template active_set_result<R> solve_active_set<R>(const active_set_data<R>&, const vector<R>&,
                                                  const vector<R>&, const R&);

hildreth_matrices make_hildreth_matrices(const qp_structure<R>& s) {
  const Eigen::LLT<matrix<R>> llt(s.E);
  require_well_posed(llt);
  const matrix<R> Einv = llt.solve(matrix<R>::Identity(s.E.rows(), s.E.cols()));
  const matrix<R>& M = s.constraints.M;
  const Eigen::Index m = M.rows();
  hildreth_matrices h;
  h.dims = {static_cast<int>(s.model.A.rows() - s.outputs), static_cast<int>(s.outputs),
            static_cast<int>(s.inputs), static_cast<int>(s.variables()), static_cast<int>(m)};
  h.EinvMt = Einv * M.transpose();
  h.Tdual = M * h.EinvMt;
  h.Kx = -(Einv * s.Fx);
  h.Kr = -(Einv * s.Fr);
  h.M = M;
  h.g0 = s.constraints.g0;
  h.Gu = s.constraints.Gu;
  h.Gx = s.constraints.Gx;
  h.neg_diag = matrix<R>(m, 1);
  h.inv_diag = matrix<R>(m, 1);
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!(h.Tdual(i, i) > 0))
      throw setup_error("dual Hessian T = M E^-1 M'",
                        "diagonal entry " + std::to_string(i + 1) + " is not positive");
    h.neg_diag(i, 0) = -h.Tdual(i, i);
    h.inv_diag(i, 0) = R(1) / h.Tdual(i, i);
  }
  return h;
}

controller_offline prepare_controller(const mpc_problem& pb, bool check_controllability) {
  if (check_controllability) require_controllable(pb.model);
  controller_offline off{build_qp<R>(pb), {},        pb.model.Cm.cast<R>(),
                         pb.limits,       pb.solver, pb.options};
  off.solver = make_hildreth_matrices(off.qp);
  return off;
}

} // namespace qmpc
