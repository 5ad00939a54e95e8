#pragma once
// The exact reference solution of a QP  min 1/2 x'Ex + x'F  s.t.  Mx <= gamma: a dual
// active-set method of the Goldfarb-Idnani family, written in the dual coordinates of
// Hildreth's procedure (T = M E^-1 M', K = gamma + M E^-1 F), templated so that it runs in the
// reference type. It starts from the unconstrained optimum, adds the most violated row, and
// raises its multiplier while the active rows stay tight, dropping a row whose multiplier
// reaches zero. Each step solves T_AA r = T_Ap for the active set A only.
//
// Hildreth run to convergence is not a reference (it can need 10^4+ sweeps); this is. Its
// answer is certified by its KKT residuals, computed in the same type (kkt.hpp).

#include <qmpc/core/kkt.hpp>
#include <qmpc/core/qp.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <string>
#include <vector>

namespace qmpc {

enum class active_set_status {
  optimal,    ///< KKT point found
  infeasible, ///< the constraints admit no point (a violated row depends on the active ones
              ///< with no multiplier left to release)
  iteration_limit
};

inline const char* to_string(active_set_status s) {
  switch (s) {
  case active_set_status::optimal: return "optimal";
  case active_set_status::infeasible: return "infeasible";
  case active_set_status::iteration_limit: return "iteration_limit";
  }
  return "?";
}

template <class S>
struct active_set_result {
  active_set_status status = active_set_status::optimal;
  vector<S> x;
  vector<S> lambda;
  std::vector<Eigen::Index> active; ///< the working set at the end (linearly independent rows)
  int iterations = 0;
  /// Degeneracy, reported rather than hidden: rows tight at the optimum beyond the independent
  /// working set (lambda then not unique), and working-set rows with a zero multiplier (strict
  /// complementarity fails).
  std::vector<Eigen::Index> tight_not_in_working_set;
  std::vector<Eigen::Index> zero_multiplier_in_working_set;
  [[nodiscard]] bool degenerate() const {
    return !tight_not_in_working_set.empty() || !zero_multiplier_in_working_set.empty();
  }
};

/// The offline part of the reference solver: E^-1 and the dual Hessian, shared by every QP
/// with the same E and M.
template <class S>
struct active_set_data {
  matrix<S> Einv;   // E^-1
  matrix<S> EinvMt; // E^-1 M'
  matrix<S> T;      // M E^-1 M'
  matrix<S> M;

  active_set_data() = default;
  active_set_data(const matrix<S>& E, const matrix<S>& M_);
};

// Out of the class body, so that `extern template` below keeps the 50-digit instantiation in
// core/src/reference.cpp (a member defined in the body is inline, and an optimising compiler
// may instantiate it in every program despite the declaration).
template <class S>
active_set_data<S>::active_set_data(const matrix<S>& E, const matrix<S>& M_) : M(M_) {
  const Eigen::LLT<matrix<S>> llt(E);
  require_well_posed(llt);
  Einv = llt.solve(matrix<S>::Identity(E.rows(), E.cols()));
  EinvMt = Einv * M.transpose();
  T = M * EinvMt;
}

/// Solves the QP exactly (up to `tol`, a scale-relative threshold for "tight" and "zero").
template <class S>
active_set_result<S> solve_active_set(const active_set_data<S>& d, const vector<S>& F,
                                      const vector<S>& gamma, const S& tol) {
  const Eigen::Index m = d.M.rows();
  active_set_result<S> res;
  const vector<S> x_unc = -(d.Einv * F);
  const vector<S> K = gamma - d.M * x_unc; // dual linear term; slack of row i = -(T lambda + K)_i
  vector<S> lambda = vector<S>::Zero(m);
  std::vector<Eigen::Index> A;
  std::vector<bool> in_A(static_cast<std::size_t>(m), false);
  S scale = S(1);
  for (Eigen::Index i = 0; i < m; ++i) {
    const S k = K(i) < S(0) ? S(-K(i)) : K(i);
    if (scale < k) scale = k;
  }
  const S eps = tol * scale;
  // slack_i = (M x - gamma)_i with x = x_unc - E^-1 M' lambda, i.e. -(K + T lambda)_i. The sum
  // T_i. lambda runs over the rows whose multiplier is not zero, in index order: the terms and
  // the order of the full dot product without its exact zeros, at the cost of the working set.
  std::vector<Eigen::Index> nonzero;
  const auto refresh_nonzero = [&] {
    nonzero.clear();
    for (Eigen::Index j = 0; j < m; ++j)
      if (lambda(j) != S(0)) nonzero.push_back(j);
  };
  const auto slack = [&](Eigen::Index i) {
    S sum = S(0);
    bool first = true;
    for (const Eigen::Index j : nonzero) {
      if (first) {
        sum = S(d.T(i, j) * lambda(j));
        first = false;
      } else {
        sum += S(d.T(i, j) * lambda(j));
      }
    }
    return S(-(K(i) + sum));
  };
  const int max_iterations = static_cast<int>(20 * m + 100);

  while (true) {
    // the most violated row outside the working set
    Eigen::Index p = -1;
    S worst = eps;
    for (Eigen::Index i = 0; i < m; ++i) {
      if (in_A[static_cast<std::size_t>(i)]) continue;
      const S s = slack(i);
      if (s > worst) {
        worst = s;
        p = i;
      }
    }
    if (p < 0) break; // primal feasible, dual feasible and complementary: optimal
    // raise lambda_p until row p is tight, dropping working rows whose multiplier reaches 0
    while (true) {
      if (++res.iterations > max_iterations) {
        res.status = active_set_status::iteration_limit;
        res.x = x_unc - d.EinvMt * lambda;
        res.lambda = lambda;
        res.active = A;
        return res;
      }
      const auto na = static_cast<Eigen::Index>(A.size());
      vector<S> r = vector<S>::Zero(na);
      S c = d.T(p, p); // Schur complement T_pp - T_pA T_AA^-1 T_Ap: how row p moves
      if (na > 0) {
        matrix<S> TAA(na, na);
        vector<S> TAp(na);
        for (Eigen::Index a = 0; a < na; ++a) {
          TAp(a) = d.T(A[static_cast<std::size_t>(a)], p);
          for (Eigen::Index b = 0; b < na; ++b)
            TAA(a, b) = d.T(A[static_cast<std::size_t>(a)], A[static_cast<std::size_t>(b)]);
        }
        r = TAA.ldlt().solve(TAp);
        c -= TAp.dot(r);
      }
      const S s_p = slack(p);
      // full step: row p becomes tight (only if it moves independently of the working set)
      // (exactly dependent rows leave c at rounding level, about 1e-48 T_pp in 50 digits)
      const bool independent = c > d.T(p, p) * S(1e-20);
      const S t_full = independent ? S(s_p / c) : S(0);
      // partial step: the first working multiplier to reach zero
      Eigen::Index drop = -1;
      S t_partial = S(0);
      for (Eigen::Index a = 0; a < na; ++a) {
        if (r(a) > S(0)) {
          const S t = lambda(A[static_cast<std::size_t>(a)]) / r(a);
          if (drop < 0 || t < t_partial) {
            t_partial = t;
            drop = a;
          }
        }
      }
      if (!independent && drop < 0) {
        res.status = active_set_status::infeasible;
        res.x = x_unc - d.EinvMt * lambda;
        res.lambda = lambda;
        res.active = A;
        return res;
      }
      const bool full = independent && (drop < 0 || t_full <= t_partial);
      const S t = full ? t_full : t_partial;
      for (Eigen::Index a = 0; a < na; ++a) lambda(A[static_cast<std::size_t>(a)]) -= t * r(a);
      lambda(p) += t;
      refresh_nonzero();
      if (full) {
        A.push_back(p);
        in_A[static_cast<std::size_t>(p)] = true;
        break;
      }
      const Eigen::Index j = A[static_cast<std::size_t>(drop)];
      lambda(j) = S(0);
      refresh_nonzero();
      in_A[static_cast<std::size_t>(j)] = false;
      A.erase(A.begin() + drop);
    }
  }
  res.x = x_unc - d.EinvMt * lambda;
  res.lambda = lambda;
  res.active = A;
  for (Eigen::Index i = 0; i < m; ++i) {
    const S s = slack(i);
    const bool tight = (s < S(0) ? S(-s) : s) <= eps;
    if (in_A[static_cast<std::size_t>(i)]) {
      if (lambda(i) <= eps) res.zero_multiplier_in_working_set.push_back(i);
    } else if (tight) {
      res.tight_not_in_working_set.push_back(i);
    }
  }
  return res;
}

// Compiled once, in core/src/reference.cpp.
extern template struct active_set_data<reference>;
extern template active_set_result<reference>
solve_active_set<reference>(const active_set_data<reference>&, const vector<reference>&,
                            const vector<reference>&, const reference&);

} // namespace qmpc
