#pragma once
// Hildreth's quadratic programming procedure (2.5.46-2.5.58, Algorithm 1 completed as in Wang).
//
// Two implementations of the same procedure:
//  - hildreth_literal: Algorithm 1 step by step, factorising E online (double and reference);
//  - hildreth_online: the microcontroller form. Everything that depends only on model, weights
//    and constraints is computed once in reference precision and rounded once into T
//    (hildreth_data); the online step is matrix-vector work and the sweeps in T, with no
//    division and no allocation (hildreth_workspace holds every buffer).

#include <qmpc/core/qp.hpp>
#include <qmpc/numerics/scalar_traits.hpp>

#include <Eigen/Cholesky>

#include <cstdint>
#include <string>
#include <vector>

namespace qmpc {

enum class hildreth_status {
  unconstrained_optimal, ///< the unconstrained optimum -E^-1 F satisfies every row
  converged,             ///< ||lambda - lambda_prev||^2 < tolerance within the budget
  budget_exhausted       ///< max_sweeps sweeps without meeting the stop test
};

inline const char* to_string(hildreth_status s) {
  switch (s) {
  case hildreth_status::unconstrained_optimal: return "unconstrained_optimal";
  case hildreth_status::converged: return "converged";
  case hildreth_status::budget_exhausted: return "budget_exhausted";
  }
  return "?";
}

template <class S>
struct hildreth_result {
  vector<S> dU;
  vector<S> lambda;
  int sweeps = 0;
  S last_dlambda2 = S(0); ///< ||lambda - lambda_prev||^2 of the last sweep
  hildreth_status status = hildreth_status::unconstrained_optimal;
};

/// Algorithm 1, literally: x = -E\F; return if feasible; T = M (E\M'); K = gamma + M (E\F);
/// Gauss-Seidel sweeps on the dual; x = -E\F - E\M' lambda.
template <class S>
hildreth_result<S> hildreth_literal(const qp_instance<S>& qp, const solver_settings& settings) {
  const Eigen::LLT<matrix<S>> llt(qp.E);
  require_well_posed(llt);
  const Eigen::Index m = qp.M.rows();
  hildreth_result<S> res;
  const vector<S> EinvF = llt.solve(qp.F);
  res.dU = -EinvF;
  res.lambda = vector<S>::Zero(m);
  bool violated = false;
  for (Eigen::Index i = 0; i < m; ++i)
    if (qp.M.row(i).dot(res.dU) > qp.gamma(i)) violated = true;
  if (!violated) return res;

  const matrix<S> T = qp.M * llt.solve(matrix<S>(qp.M.transpose())); // m x m, (2.5.56)
  const vector<S> K = qp.gamma + qp.M * EinvF;                       // m, (2.5.57)
  vector<S> lambda = vector<S>::Zero(m);
  res.status = hildreth_status::budget_exhausted;
  for (int sweep = 1; sweep <= settings.max_sweeps; ++sweep) {
    const vector<S> lambda_prev = lambda;
    for (Eigen::Index i = 0; i < m; ++i) {
      const S w = T.row(i).dot(lambda) - T(i, i) * lambda(i) + K(i);
      const S candidate = -w / T(i, i);
      lambda(i) = candidate > S(0) ? candidate : S(0);
    }
    const vector<S> d = lambda - lambda_prev;
    res.last_dlambda2 = d.dot(d);
    res.sweeps = sweep;
    if (res.last_dlambda2 < S(settings.tolerance)) {
      res.status = hildreth_status::converged;
      break;
    }
  }
  res.lambda = lambda;
  res.dU = -EinvF - llt.solve(vector<S>(qp.M.transpose() * lambda));
  return res;
}

/// The offline part, rounded once into T from reference precision.
template <class T>
struct hildreth_data {
  matrix<T> Kx;       // nu x (n+q): unconstrained optimum gain on x(k), -E^-1 Fx
  matrix<T> Kr;       // nu x q: gain on r(k), -E^-1 Fr
  matrix<T> M;        // m x nu
  vector<T> g0;       // m: gamma = g0 + Gu u(k-1) + Gx x(k)
  matrix<T> Gu;       // m x p
  matrix<T> Gx;       // m x (n+q)
  matrix<T> Tdual;    // m x m: M E^-1 M', (2.5.56)
  vector<T> neg_diag; // m: -T_ii
  vector<T> inv_diag; // m: 1 / T_ii (the online step never divides)
  matrix<T> EinvMt;   // nu x m: E^-1 M'
  T tolerance;        // the stop test's tolerance, rounded into T
  int max_sweeps = 40;
};

/// A reference matrix rounded once into T; throws setup_error naming the matrix and the entry
/// when a value lies outside T's range.
template <scalar T>
matrix<T> round_into(const matrix<reference>& X, const std::string& what) {
  const double lo = scalar_traits<T>::lowest();
  const double hi = scalar_traits<T>::highest();
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      const double v = scalar_traits<reference>::to_double(X(i, j));
      if (v < lo || v > hi)
        throw setup_error(what, "entry (" + std::to_string(i + 1) + ", " + std::to_string(j + 1) +
                                    ") = " + std::to_string(v) + " does not fit " +
                                    scalar_traits<T>::name() + " (range " + std::to_string(lo) +
                                    " to " + std::to_string(hi) + ")");
    }
  }
  return matrix_cast<T>(X);
}

/// Computes the offline data in reference precision and rounds it once into T.
template <scalar T>
hildreth_data<T> make_hildreth_data(const qp_structure<reference>& s,
                                    const solver_settings& settings) {
  using R = reference;
  const Eigen::LLT<matrix<R>> llt(s.E);
  require_well_posed(llt);
  const matrix<R> Einv = llt.solve(matrix<R>::Identity(s.E.rows(), s.E.cols()));
  const matrix<R>& M = s.constraints.M;
  const matrix<R> EinvMt = Einv * M.transpose();
  const matrix<R> Tdual = M * EinvMt;
  hildreth_data<T> d;
  d.Kx = round_into<T>(-(Einv * s.Fx), "unconstrained gain -E^-1 Fx");
  d.Kr = round_into<T>(-(Einv * s.Fr), "unconstrained gain -E^-1 Fr");
  d.M = round_into<T>(M, "constraint matrix M");
  d.g0 = round_into<T>(s.constraints.g0, "constraint bounds g0");
  d.Gu = round_into<T>(s.constraints.Gu, "constraint gain Gu");
  d.Gx = round_into<T>(s.constraints.Gx, "constraint gain Gx");
  d.Tdual = round_into<T>(Tdual, "dual Hessian T = M E^-1 M'");
  d.EinvMt = round_into<T>(EinvMt, "E^-1 M'");
  const Eigen::Index m = M.rows();
  matrix<R> neg(m, 1);
  matrix<R> inv(m, 1);
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!(Tdual(i, i) > 0))
      throw setup_error("dual Hessian T = M E^-1 M'",
                        "diagonal entry " + std::to_string(i + 1) + " is not positive");
    neg(i, 0) = -Tdual(i, i);
    inv(i, 0) = R(1) / Tdual(i, i);
  }
  d.neg_diag = round_into<T>(neg, "-T_ii");
  d.inv_diag = round_into<T>(inv, "1 / T_ii");
  d.tolerance = scalar_traits<T>::from_double(settings.tolerance);
  d.max_sweeps = settings.max_sweeps;
  return d;
}

/// Every buffer of the online step, allocated once.
template <class T>
struct hildreth_workspace {
  vector<T> x_unc;       // nu: -E^-1 F
  vector<T> K;           // m: gamma + M E^-1 F = gamma - M x_unc
  vector<T> lambda;      // m
  vector<T> lambda_prev; // m
  vector<T> dU;          // nu
  vector<T> dlambda2;    // max_sweeps: ||lambda - lambda_prev||^2 after each sweep
  /// After each sweep, a hash of the rows with lambda_i > 0, so that the sweep at which two
  /// representations' active sets part can be found.
  std::vector<std::uint64_t> active_fingerprint;
  int sweeps = 0;
  T last_dlambda2 = T(0);
  hildreth_status status = hildreth_status::unconstrained_optimal;

  explicit hildreth_workspace(const hildreth_data<T>& d)
      : x_unc(vector<T>::Zero(d.Kx.rows())), K(vector<T>::Zero(d.M.rows())),
        lambda(vector<T>::Zero(d.M.rows())), lambda_prev(vector<T>::Zero(d.M.rows())),
        dU(vector<T>::Zero(d.Kx.rows())), dlambda2(vector<T>::Zero(d.max_sweeps)),
        active_fingerprint(static_cast<std::size_t>(d.max_sweeps), 0) {}
};

/// The online step: Hildreth on the QP at state x(k), reference r(k) and input u(k-1).
/// warm_start keeps the workspace's lambda from the previous call as the starting point.
template <scalar T>
hildreth_status hildreth_online(const hildreth_data<T>& d, hildreth_workspace<T>& ws,
                                const vector<T>& x, const vector<T>& r, const vector<T>& u_prev,
                                bool warm_start) {
  const Eigen::Index nu = d.Kx.rows();
  const Eigen::Index m = d.M.rows();
  const T zero = T(0);
  // x_unc = Kx x + Kr r = -E^-1 F, (2.5.54) with lambda = 0
  using tr = scalar_traits<T>;
  for (Eigen::Index i = 0; i < nu; ++i) {
    ws.x_unc(i) = dot_accumulator<T>().add(d.Kx.row(i), x).add(d.Kr.row(i), r).result();
    tr::observe("x_unc", ws.x_unc(i));
  }
  // K = gamma - M x_unc with gamma = g0 + Gu u(k-1) + Gx x, (2.5.57); row i is violated by
  // the unconstrained optimum exactly when K_i < 0
  bool violated = false;
  for (Eigen::Index i = 0; i < m; ++i) {
    const T gamma_i =
        dot_accumulator<T>().add(d.Gu.row(i), u_prev).add(d.Gx.row(i), x).result() + d.g0(i);
    tr::observe("gamma", gamma_i);
    const T m_x = dot<T>(d.M.row(i), ws.x_unc);
    tr::observe("M x_unc", m_x);
    ws.K(i) = gamma_i - m_x;
    tr::observe("K", ws.K(i));
    if (ws.K(i) < zero) violated = true;
  }
  ws.sweeps = 0;
  ws.last_dlambda2 = zero;
  if (!violated) {
    ws.dU = ws.x_unc;
    for (Eigen::Index i = 0; i < nu; ++i) tr::observe("dU", ws.dU(i));
    ws.lambda.setZero();
    ws.status = hildreth_status::unconstrained_optimal;
    return ws.status;
  }
  if (!warm_start) ws.lambda.setZero();
  ws.status = hildreth_status::budget_exhausted;
  for (int sweep = 1; sweep <= d.max_sweeps; ++sweep) {
    ws.lambda_prev = ws.lambda;
    for (Eigen::Index i = 0; i < m; ++i) {
      // w = T(i,:) lambda - T_ii lambda_i + K_i;  lambda_i = max(0, -w / T_ii)
      const T w = dot_accumulator<T>()
                      .add(d.Tdual.row(i), ws.lambda)
                      .add_product(d.neg_diag(i), ws.lambda(i))
                      .result() +
                  ws.K(i);
      tr::observe("w", w);
      const T candidate = -(w * d.inv_diag(i));
      ws.lambda(i) = candidate > zero ? candidate : zero;
      tr::observe("lambda", ws.lambda(i));
    }
    std::uint64_t fingerprint = 0xcbf29ce484222325ULL;
    for (Eigen::Index i = 0; i < m; ++i)
      if (zero < ws.lambda(i))
        fingerprint = (fingerprint ^ static_cast<std::uint64_t>(i + 1)) * 0x100000001b3ULL;
    ws.active_fingerprint[static_cast<std::size_t>(sweep - 1)] = fingerprint;
    dot_accumulator<T> norm2;
    for (Eigen::Index i = 0; i < m; ++i) {
      const T diff = ws.lambda(i) - ws.lambda_prev(i);
      norm2.add_product(diff, diff);
    }
    ws.last_dlambda2 = norm2.result();
    tr::observe("dlambda2", ws.last_dlambda2);
    ws.dlambda2(sweep - 1) = ws.last_dlambda2;
    ws.sweeps = sweep;
    if (ws.last_dlambda2 < d.tolerance) {
      ws.status = hildreth_status::converged;
      break;
    }
  }
  // dU = -E^-1 F - E^-1 M' lambda, (2.5.54)
  for (Eigen::Index i = 0; i < nu; ++i) {
    const T correction = dot<T>(d.EinvMt.row(i), ws.lambda);
    tr::observe("E^-1 M' lambda", correction);
    ws.dU(i) = ws.x_unc(i) - correction;
    tr::observe("dU", ws.dU(i));
  }
  return ws.status;
}

} // namespace qmpc
