#pragma once
// Host side of Hildreth's procedure (2.5.46-2.5.58, Algorithm 1 completed as in Wang):
//  - hildreth_literal: Algorithm 1 step by step, factorising E online (double and reference),
//    an independent check of the online form;
//  - the offline part of the online form (hildreth_step.hpp): everything that depends only on
//    model, weights and constraints, computed once in reference precision
//    (make_hildreth_matrices) and rounded once into T (make_hildreth_data), with the buffers
//    the step writes (hildreth_workspace).

#include <qmpc/core/hildreth_step.hpp>
#include <qmpc/core/qp.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Cholesky>

#include <array>
#include <charconv>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace qmpc {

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

/// The offline matrices of the online step, exact to 50 digits.
struct hildreth_matrices {
  step_dims dims;
  matrix<reference> Kx;       // nu x (n+q): -E^-1 Fx
  matrix<reference> Kr;       // nu x q: -E^-1 Fr
  matrix<reference> M;        // m x nu
  matrix<reference> g0;       // m x 1
  matrix<reference> Gu;       // m x p
  matrix<reference> Gx;       // m x (n+q)
  matrix<reference> Tdual;    // m x m: M E^-1 M', (2.5.56)
  matrix<reference> EinvMt;   // nu x m: E^-1 M'
  matrix<reference> neg_diag; // m x 1: -T_ii
  matrix<reference> inv_diag; // m x 1: 1 / T_ii
};

/// Computes the offline matrices in reference precision; throws setup_error when E is not
/// positive definite or a diagonal entry of T is not positive. Compiled once (core/src).
hildreth_matrices make_hildreth_matrices(const qp_structure<reference>& s);

/// A value of the offline data that the format cannot hold: which matrix, which entry. The
/// numbers are said exactly (the shortest text that reads back as the same double, or the
/// format's exact ends where they are no doubles), so that a value just beyond the format's end
/// does not read as the end itself (q1.30 ends at 1.9999999990686774, not "2.000000").
class format_range_error : public setup_error {
public:
  format_range_error(const std::string& matrix_name, Eigen::Index row, Eigen::Index col,
                     double value, const std::string& format, double lowest, double highest,
                     const std::string& lowest_text = {}, const std::string& highest_text = {})
      : setup_error(matrix_name,
                    "entry (" + std::to_string(row + 1) + ", " + std::to_string(col + 1) +
                        ") = " + exact_text(value) + " does not fit " + format + " (range " +
                        (lowest_text.empty() ? exact_text(lowest) : lowest_text) + " to " +
                        (highest_text.empty() ? exact_text(highest) : highest_text) + ")"),
        row_(row), col_(col), value_(value), lowest_(lowest), highest_(highest) {}
  [[nodiscard]] Eigen::Index row() const noexcept { return row_; } ///< from 0
  [[nodiscard]] Eigen::Index col() const noexcept { return col_; } ///< from 0
  [[nodiscard]] double value() const noexcept { return value_; }
  [[nodiscard]] double lowest() const noexcept { return lowest_; }
  [[nodiscard]] double highest() const noexcept { return highest_; }

private:
  static std::string exact_text(double v) {
    std::array<char, 32> text{};
    const auto end = std::to_chars(text.data(), text.data() + text.size(), v).ptr;
    return {text.data(), end};
  }
  Eigen::Index row_, col_;
  double value_, lowest_, highest_;
};

/// A reference matrix rounded once into T, row-major; throws format_range_error naming the
/// matrix and the entry when a value lies outside T's range. A Q format's ends are compared
/// exactly, in reference precision: those of 64-bit storage are no doubles (q31.32 ends at
/// 2^31 - 2^-32, which is 2^31 as a double, and would let 2^31 through, saturated).
template <scalar T>
std::vector<T> round_into(const matrix<reference>& X, const std::string& what) {
  using tr = scalar_traits<T>;
  const double lo = tr::lowest();
  const double hi = tr::highest();
  constexpr bool exact_ends = tr::kind == scalar_kind::fixed_point && accumulator_width_known<T>;
  reference lo_exact = lo, hi_exact = hi;
  std::string lo_text, hi_text; // the exact ends, where the doubles are not
  if constexpr (exact_ends) {
    hi_exact = to_reference(tr::from_raw_clamped(std::numeric_limits<std::int64_t>::max()));
    lo_exact = -hi_exact - ldexp(reference(1), -tr::fraction_bits()); // two's complement
    if (reference(hi) != hi_exact) hi_text = hi_exact.str(0);
    if (reference(lo) != lo_exact) lo_text = lo_exact.str(0);
  }
  std::vector<T> out;
  out.reserve(static_cast<std::size_t>(X.size()));
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      const double v = scalar_traits<reference>::to_double(X(i, j));
      const bool outside = exact_ends ? X(i, j) < lo_exact || X(i, j) > hi_exact : v < lo || v > hi;
      if (outside)
        throw format_range_error(what, i, j, v, std::string(tr::name()), lo, hi, lo_text, hi_text);
      out.push_back(from_reference<T>(X(i, j)));
    }
  }
  return out;
}

/// The offline data in T, owned; view() is what the step reads.
template <class T>
struct hildreth_data {
  step_dims dims;
  std::vector<T> Kx, Kr, M, g0, Gu, Gx, Tdual, neg_diag, inv_diag, EinvMt;
  T tolerance{};
  int max_sweeps = 40;
  dual_update update = dual_update::incremental;
  bool relaxed = false;
  T omega{};
  stop_rule stop = stop_rule::dlambda;
  T kkt_tolerance{};
  T lambda_guard{};                    ///< fixed point: see hildreth_view
  std::vector<int> partner;            ///< two-sided rows: see hildreth_view (empty: off)
  std::vector<int> pair_rows, pair_of; ///< two-sided rows: see hildreth_view (pair_up)
  std::vector<T> pair_T;               ///< two-sided rows: the pairs' dual Hessian (pair_up)
  int polish_rounds = 0;               ///< polish: see hildreth_view (0: off)
  T polish_pivot{};
  int dU_entries = 0; ///< see hildreth_view (0: all nu)

  /// Two-sided rows (a remedy): rows i and opposite[i] (-1: none; see opposite_rows) become one
  /// dual variable; the pairs and their dual Hessian are taken from Tdual (set it first).
  void pair_up(std::vector<int> opposite) {
    const int m = dims.m;
    if (opposite.size() != static_cast<std::size_t>(m))
      throw setup_error("solver.two_sided",
                        "expected a partner for each of the " + std::to_string(m) + " rows");
    for (int i = 0; i < m; ++i) {
      const int o = opposite[static_cast<std::size_t>(i)];
      if (o != -1 && (o < 0 || o >= m || o == i || opposite[static_cast<std::size_t>(o)] != i))
        throw setup_error("solver.two_sided", "row " + std::to_string(i + 1) +
                                                  ": expected no partner or one that pairs back");
    }
    partner = std::move(opposite);
    pair_rows.clear();
    pair_of.assign(static_cast<std::size_t>(m), -1);
    for (int i = 0; i < m; ++i) {
      const int o = partner[static_cast<std::size_t>(i)];
      const auto at = static_cast<std::size_t>(i);
      if (o >= 0 && o < i) {
        pair_of[at] = pair_of[static_cast<std::size_t>(o)];
      } else {
        pair_of[at] = static_cast<int>(pair_rows.size());
        pair_rows.push_back(i);
      }
    }
    const auto mp = pair_rows.size();
    pair_T.assign(mp * mp, T{});
    for (std::size_t t = 0; t < mp; ++t)
      for (std::size_t u = 0; u < mp; ++u)
        pair_T[t * mp + u] = Tdual[static_cast<std::size_t>(pair_rows[t] * m + pair_rows[u])];
  }

  [[nodiscard]] hildreth_view<T> view() const {
    if (partner.size() != pair_of.size()) // partner set without its pairs: no sweep would run
      throw setup_error("solver.two_sided", "expected the pairs built with pair_up");
    return {dims,
            Kx.data(),
            Kr.data(),
            M.data(),
            g0.data(),
            Gu.data(),
            Gx.data(),
            Tdual.data(),
            neg_diag.data(),
            inv_diag.data(),
            EinvMt.data(),
            tolerance,
            max_sweeps,
            update,
            relaxed,
            omega,
            stop,
            kkt_tolerance,
            lambda_guard,
            partner.empty() ? nullptr : partner.data(),
            pair_rows.data(),
            pair_of.data(),
            pair_T.data(),
            static_cast<int>(pair_rows.size()),
            polish_rounds,
            polish_pivot,
            dU_entries};
  }
};

/// Fixed point: the largest lambda L (as a value of T) such that sum_j |T_ij| L + |T_ii| L
/// stays within the accumulator for every row i; computed exactly on the raw integers. Zero
/// (incremental never used) for a fixed-point type that does not state its accumulator's width.
template <scalar T>
T dual_lambda_guard(const std::vector<T>& Tdual, const std::vector<T>& neg_diag, int m) {
  using traits = scalar_traits<T>;
  if constexpr (!accumulator_can_overflow<T> || !accumulator_width_known<T>) {
    return T(0);
  } else {
    int128 widest = 1;
    for (int i = 0; i < m; ++i) {
      int128 row = 0;
      for (int j = 0; j < m; ++j) {
        const std::int64_t r = traits::to_raw(Tdual[static_cast<std::size_t>(i * m + j)]);
        row += r < 0 ? -static_cast<int128>(r) : static_cast<int128>(r);
      }
      const std::int64_t nd = traits::to_raw(neg_diag[static_cast<std::size_t>(i)]);
      row += nd < 0 ? -static_cast<int128>(nd) : static_cast<int128>(nd);
      if (row > widest) widest = row;
    }
    const int bits = traits::accumulator_bits();
    const int128 acc_max = bits >= 128 ? static_cast<int128>(~static_cast<uint128>(0) >> 1)
                                       : (static_cast<int128>(1) << (bits - 1)) - 1;
    const int128 limit = acc_max / widest;
    const int128 top = std::numeric_limits<std::int64_t>::max();
    return traits::from_raw_clamped(static_cast<std::int64_t>(limit < top ? limit : top));
  }
}

/// Two-sided rows: for each row of M the first unpaired row that is exactly its negative (a
/// lower and an upper limit of the same combination of moves), or -1.
inline std::vector<int> opposite_rows(const matrix<reference>& M) {
  const auto rows = static_cast<int>(M.rows());
  std::vector<int> partner(static_cast<std::size_t>(rows), -1);
  for (int i = 0; i < rows; ++i) {
    if (partner[static_cast<std::size_t>(i)] >= 0) continue;
    for (int j = i + 1; j < rows; ++j) {
      if (partner[static_cast<std::size_t>(j)] >= 0) continue;
      if ((M.row(i) + M.row(j)).cwiseAbs().maxCoeff() == 0 && M.row(i).cwiseAbs().maxCoeff() != 0) {
        partner[static_cast<std::size_t>(i)] = j;
        partner[static_cast<std::size_t>(j)] = i;
        break;
      }
    }
  }
  return partner;
}

/// Rounds the offline matrices once into T.
template <scalar T>
hildreth_data<T> make_hildreth_data(const hildreth_matrices& h, const solver_settings& settings) {
  hildreth_data<T> d;
  d.dims = h.dims;
  d.Kx = round_into<T>(h.Kx, "unconstrained gain -E^-1 Fx");
  d.Kr = round_into<T>(h.Kr, "unconstrained gain -E^-1 Fr");
  d.M = round_into<T>(h.M, "constraint matrix M");
  d.g0 = round_into<T>(h.g0, "constraint bounds g0");
  d.Gu = round_into<T>(h.Gu, "constraint gain Gu");
  d.Gx = round_into<T>(h.Gx, "constraint gain Gx");
  d.Tdual = round_into<T>(h.Tdual, "dual Hessian T = M E^-1 M'");
  d.EinvMt = round_into<T>(h.EinvMt, "E^-1 M'");
  d.neg_diag = round_into<T>(h.neg_diag, "-T_ii");
  d.inv_diag = round_into<T>(h.inv_diag, "1 / T_ii");
  d.tolerance = scalar_traits<T>::from_double(settings.tolerance);
  d.max_sweeps = settings.max_sweeps;
  d.update = settings.update;
  d.relaxed = settings.relaxation != 1;
  d.stop = settings.stop;
  // rounded only when used (1 does not fit every format)
  if (d.relaxed) d.omega = scalar_traits<T>::from_double(settings.relaxation);
  if (d.stop == stop_rule::kkt || settings.polish_rounds > 0)
    d.kkt_tolerance = scalar_traits<T>::from_double(settings.kkt_tolerance);
  d.lambda_guard = dual_lambda_guard<T>(d.Tdual, d.neg_diag, d.dims.m);
  if (settings.two_sided) {
    if (d.relaxed) // the pair's joint update has no relaxed form
      throw setup_error("solver.two_sided", solver_settings::two_sided_with_relaxation);
    d.pair_up(opposite_rows(h.M));
  }
  if (settings.polish_rounds > 0) {
    if constexpr (!divides<T>) {
      throw setup_error("solver.polish_rounds", std::string("the polish divides; ") +
                                                    scalar_traits<T>::name() + " has no division");
    } else {
      d.polish_rounds = settings.polish_rounds;
      // a pivot below this share of T_ii is rounding: the row depends on the earlier ones
      d.polish_pivot =
          scalar_traits<T>::from_double(std::max(1e-9, 64 * scalar_traits<T>::resolution()));
    }
  }
  return d;
}

/// Computes the offline data in reference precision and rounds it once into T.
template <scalar T>
hildreth_data<T> make_hildreth_data(const qp_structure<reference>& s,
                                    const solver_settings& settings) {
  return make_hildreth_data<T>(make_hildreth_matrices(s), settings);
}

/// Every buffer of the online step, allocated once (zero-initialised: a warm start on the
/// first call starts from lambda = 0).
template <class T>
struct hildreth_workspace {
  vector<T> x_unc, K, lambda, dU;
  std::vector<typename scalar_traits<T>::accumulator> g; ///< T lambda (dual_update::incremental)
  std::vector<T> polish_work;                            ///< the polish's factor, solves and slacks
  std::vector<int> polish_rows;
  std::vector<typename scalar_traits<T>::accumulator> polish_sums; ///< the polish's slack sums

  explicit hildreth_workspace(const step_dims& d)
      : x_unc(vector<T>::Constant(d.nu, T{})), K(vector<T>::Constant(d.m, T{})),
        lambda(vector<T>::Constant(d.m, T{})), dU(vector<T>::Constant(d.nu, T{})),
        g(static_cast<std::size_t>(d.m), scalar_traits<T>::zero_accumulator()),
        polish_work(static_cast<std::size_t>(polish_work_size(d)), T{}),
        polish_rows(static_cast<std::size_t>(polish_rows_size(d)), 0),
        polish_sums(static_cast<std::size_t>(d.m), scalar_traits<T>::zero_accumulator()) {}
  [[nodiscard]] hildreth_buffers<T> buffers() {
    return {x_unc.data(), K.data(),           lambda.data(),      g.data(),
            dU.data(),    polish_work.data(), polish_rows.data(), polish_sums.data()};
  }
};

/// The step on Eigen vectors (host convenience; the arithmetic is hildreth_step's).
template <class T, class Trace = no_trace>
hildreth_outcome<T> hildreth_online(const hildreth_data<T>& d, hildreth_workspace<T>& ws,
                                    const vector<T>& x, const vector<T>& r, const vector<T>& u_prev,
                                    bool warm_start, Trace&& trace = {}) {
  return hildreth_step(d.view(), ws.buffers(), x.data(), r.data(), u_prev.data(), warm_start,
                       trace);
}

// The online step in reference precision (and, where asked, in double and float) compiled
// once, in core/src/reference.cpp (the portable step header, hildreth_step.hpp, says nothing of
// it: a target build instantiates the step itself).
#define QMPC_ONLINE_STEP_INSTANCE(prefix, T)                                                       \
  prefix hildreth_data<T> make_hildreth_data<T>(const hildreth_matrices&, const solver_settings&); \
  prefix hildreth_outcome<T> hildreth_step<T, no_trace>(const hildreth_view<T>&,                   \
                                                        const hildreth_buffers<T>&, const T*,      \
                                                        const T*, const T*, bool, no_trace&);      \
  prefix hildreth_outcome<T> hildreth_online<T, no_trace>(                                         \
      const hildreth_data<T>&, hildreth_workspace<T>&, const vector<T>&, const vector<T>&,         \
      const vector<T>&, bool, no_trace&&)
QMPC_ONLINE_STEP_INSTANCE(extern template, reference);
// double and float only where asked: the test programs (built at -O0 or -O1, where a copy of
// their own would be slow and, the linker keeping the first, could stand in for the library's)
// and the fuzz harnesses (which then compile less); code built to run fast, the engine and the
// benchmarks, instantiates and inlines the step itself (measured: the f64 loop about 7% slower
// through the library's copy)
#ifdef QMPC_SHARED_HOST_STEP
QMPC_ONLINE_STEP_INSTANCE(extern template, double);
QMPC_ONLINE_STEP_INSTANCE(extern template, float);
#endif

} // namespace qmpc
