#pragma once
// The online step, the hot loop: Hildreth's procedure (2.5.46-2.5.58, Algorithm 1 completed as
// in Wang) on the QP at state x(k), reference r(k) and input u(k-1), in the scalar type T.
//
// Everything that depends only on model, weights and constraints was computed offline in
// reference precision and rounded once into T (hildreth_view points at it: row-major arrays,
// in RAM on the host, constant arrays in flash on a target). The step is matrix-vector work
// and the sweeps: no division, no allocation, no exceptions, no I/O. Portable.
//
// Diagnostics are a policy: `Trace` sees every named quantity as it is computed and the
// multipliers after every sweep. The default, no_trace, does nothing and compiles away, so the
// step a target runs is the step the host verifies, bit for bit.

#include <qmpc/core/quantity.hpp>
#include <qmpc/core/step_options.hpp>
#include <qmpc/numerics/scalar_traits.hpp>

#include <concepts>
#include <cstdint>
#include <type_traits>

// The sweep's helpers are lambdas; inlined, they cost what the code written out in the loop
// would (GCC otherwise outlines them once a second call site appears).
#if defined(__GNUC__)
#define QMPC_STEP_INLINE __attribute__((always_inline))
#else
#define QMPC_STEP_INLINE
#endif

namespace qmpc {

/// The rows the step's code handles: `any` (the seed's rows and two-sided ones, a remedy), or
/// `seed_only`, which leaves the two-sided rows' code out, for firmware that does not use them
/// (qmpc export's step where the scenario has none; the view's partner must then be nullptr,
/// which the exported header asserts). A template argument: each is a step of its own name.
enum class step_rows : std::uint8_t { any, seed_only };

enum class hildreth_status : std::uint8_t {
  unconstrained_optimal, ///< the unconstrained optimum -E^-1 F satisfies every row
  converged,             ///< ||lambda - lambda_prev||^2 < tolerance within the budget
  budget_exhausted       ///< max_sweeps sweeps without meeting the stop test
};

constexpr const char* to_string(hildreth_status s) {
  switch (s) {
  case hildreth_status::unconstrained_optimal: return "unconstrained_optimal";
  case hildreth_status::converged: return "converged";
  case hildreth_status::budget_exhausted: return "budget_exhausted";
  }
  return "?";
}

/// Sizes: n plant states, q outputs, p inputs, nu = N_c p decision variables, m constraint rows.
struct step_dims {
  int n = 0;
  int q = 0;
  int p = 0;
  int nu = 0;
  int m = 0;
  [[nodiscard]] constexpr int nx() const { return n + q; } ///< augmented state size
};

/// The offline data the step reads, row-major.
template <class T>
struct hildreth_view {
  step_dims dims;
  const T* Kx;       // nu x nx: unconstrained optimum gain on x(k), -E^-1 Fx
  const T* Kr;       // nu x q: gain on r(k), -E^-1 Fr
  const T* M;        // m x nu
  const T* g0;       // m: gamma = g0 + Gu u(k-1) + Gx x(k)
  const T* Gu;       // m x p
  const T* Gx;       // m x nx
  const T* Tdual;    // m x m: M E^-1 M', (2.5.56)
  const T* neg_diag; // m: -T_ii
  const T* inv_diag; // m: 1 / T_ii (the online step never divides)
  const T* EinvMt;   // nu x m: E^-1 M'
  T tolerance;       // the stop test's tolerance, rounded into T
  int max_sweeps;    // the budget (the seed: 40)
  dual_update update;
  bool relaxed;    ///< a remedy: projected over-relaxation (SOR) with factor omega (seed: off)
  T omega;         ///< in (0, 2); lambda_i = max(0, lambda_i + omega (candidate - lambda_i))
  stop_rule stop;  ///< the seed: dlambda
  T kkt_tolerance; ///< stop_rule::kkt: the largest row residual that counts as optimal
  /// Fixed point: the largest lambda for which no sum of a row, sum_j |T_ij| lambda_j +
  /// |T_ii| lambda_i, can leave the accumulator (incremental falls back to full above it).
  /// Unused in floating point.
  T lambda_guard;
  /// A remedy, two-sided rows: partner[i] is the row of M opposite to row i (-1: none), and each
  /// such pair is one two-sided limit with one dual variable. nullptr: the seed's row-by-row sweep.
  const int* partner;
  /// two-sided rows: the sweeps run over `pairs` rows of the dual, one per pair of opposite rows
  /// (its first row stands for it) and one per unpaired row. pair_rows[t]: the row of M standing
  /// for pair t (ascending); pair_of[i]: the pair of row i (m entries); pair_T: the pairs' dual
  /// Hessian, pairs x pairs, pair_T[t][u] = T(pair_rows[t], pair_rows[u]). Pair t's variable is
  /// nu_t = lambda_i - lambda_o (its own row's multiplier less its opposite's): T lambda on the
  /// standing rows is pair_T nu, and on an opposite row its negative.
  const int* pair_rows;
  const int* pair_of;
  const T* pair_T;
  int pairs;
  /// A remedy, polish: after the sweeps, up to this many rounds of solving the KKT system on a
  /// guessed active set (hildreth_polish). 0: the seed, none.
  int polish_rounds;
  /// polish: a row joins the active set when its LDL' pivot exceeds polish_pivot T_ii
  T polish_pivot;
  /// The entries of dU the step computes after the sweeps, the first ones: a receding-horizon
  /// controller applies only the first p (its moves at k), so a target's step need not compute
  /// the later moves of the sequence, (nu - p) m products a constrained step; each entry it does
  /// compute has the same bits either way. 0 (the default), or fewer than p: all nu.
  int dU_entries = 0;
};

namespace detail {
struct no_accumulator {
  using accumulator = int;
};
} // namespace detail

/// The accumulator type of T, or (for a type without traits) the readable refusal.
template <class T>
struct step_accumulator {
  static_assert(has_scalar_traits<T>,
                "qmpc: the controller runs on a type with a qmpc::scalar_traits<T> "
                "specialisation (see numerics/scalar_traits.hpp); this type has none");
  using type = typename std::conditional_t<has_scalar_traits<T>, scalar_traits<T>,
                                           detail::no_accumulator>::accumulator;
};

/// -acc in T's accumulator, exactly (the fixed-point formats' negate; elsewhere the
/// accumulator is a value of its type).
template <class T>
constexpr typename step_accumulator<T>::type
negated(const typename step_accumulator<T>::type& acc) {
  if constexpr (requires { scalar_traits<T>::negate(acc); }) {
    return scalar_traits<T>::negate(acc);
  } else {
    return -acc;
  }
}

/// The buffers the step writes.
template <class T>
struct hildreth_buffers {
  T* x_unc;                              // nu: -E^-1 F
  T* K;                                  // m: gamma + M E^-1 F = gamma - M x_unc
  T* lambda;                             // m (kept between calls for a warm start)
  typename step_accumulator<T>::type* g; // m: T lambda (incremental; two-sided: pair_T nu, pairs)
  T* dU;                                 // nu: the move sequence
  T* polish_work;   // polish: polish_work_size (L, D, y, lambda_A, slack); unused without it
  int* polish_rows; // polish: polish_rows_size (the guess, the active set, the next guess, marks)
  typename step_accumulator<T>::type* polish_sums; // polish: m, the slacks' sums T(:, A) lambda_A
};

template <class T>
struct hildreth_outcome {
  hildreth_status status;
  int sweeps;      ///< the procedure's sweeps (the budget when it ran out)
  T last_dlambda2; ///< ||lambda - lambda_prev||^2 of the last sweep
  bool polished;   ///< polish: lambda is the polished KKT point (the sweeps' lambda otherwise)
  /// The sweeps computed: fewer than `sweeps` where a sweep left every lambda_i as it was and the
  /// step knew that the rest of the budget would repeat it (repeats_are_exact).
  int computed_sweeps = 0;
};

/// The entries of dU the step computes after the sweeps: the first dU_entries, or all nu where
/// dU_entries is 0 or fewer than the p moves a controller applies.
template <class T>
constexpr int computed_moves(const hildreth_view<T>& d) {
  return d.dU_entries >= d.dims.p && d.dU_entries < d.dims.nu ? d.dU_entries : d.dims.nu;
}

/// The trace policy that records nothing.
struct no_trace {
  template <class T>
  constexpr void value(quantity, const T&) noexcept {}
  template <class T>
  constexpr void sweep_done(int, const T*, int, const T&) noexcept {}
};

/// The polish's buffers (hildreth_buffers::polish_work, polish_rows), in elements.
constexpr int polish_work_size(const step_dims& d) { return d.nu * d.nu + 3 * d.nu + d.m; }
constexpr int polish_rows_size(const step_dims& d) { return 3 * d.m + 3 * d.nu; }

/// Whether T divides (the polish does; the rest of the step never divides).
template <class T>
inline constexpr bool divides = requires(T a, T b) {
  { a / b } -> std::convertible_to<T>;
};

/// polish, in a type that rounds relative to a value's size (rounds_relative): whether the KKT
/// point it found stays one whatever its roundings did. With u the unit roundoff, a terms in A and
/// lambda_A >= 0:
///  - the computed slack s_i = T(i, A) lambda_A + K_i is within (a + 1) u S_i of its exact value,
///    S_i = sum_j |T_ij| lambda_j + |K_i|;
///  - the applied move dU = x_unc - E^-1 M' lambda is computed to (a + 1) u D_k in each entry,
///    D_k = sum_j |(E^-1 M')_kj| lambda_j + |x_unc_k|, which moves row i's slack gamma_i - M_i dU
///    by up to sum_k |M_ik| (a + 1) u D_k.
/// The bound taken is e_i = (a + 2) epsilon (S_i + sum_k |M_ik| D_k), epsilon = 2u: twice the
/// sum of those two, which also covers the data's own rounding into T (u, relative, per entry)
/// and the bound's own roundings. The point is kept when every active row has |s_i| + e_i below
/// the tolerance and every other row s_i - e_i above -tolerance. Huge multipliers (nearly
/// dependent rows that pass the pivot test) give huge bounds: where the slacks computed in T could
/// be off by more than the tolerance, the polish keeps the sweeps' lambda. in_A marks the rows of
/// A (m entries, nonzero in A). Writes D into D_work (nu entries).
template <class T>
bool polish_clear_of_rounding(const hildreth_view<T>& d, const hildreth_buffers<T>& b, const int* A,
                              const int* in_A, const T* lA, int a, const T* s, T* D_work) {
  const int m = d.dims.m;
  const int nu = d.dims.nu;
  const T zero = T(0);
  const auto magnitude = [&](const T& v) { return v < zero ? -v : v; };
  for (int k = 0; k < nu; ++k) {
    T sum = magnitude(b.x_unc[k]);
    for (int j = 0; j < a; ++j) sum = sum + magnitude(d.EinvMt[k * m + A[j]]) * lA[j];
    D_work[k] = sum;
  }
  T factor = zero;
  const T eps = relative_epsilon<T>();
  for (int j = 0; j < a + 2; ++j) factor = factor + eps;
  const T tol = d.kkt_tolerance;
  for (int i = 0; i < m; ++i) {
    T sum = magnitude(b.K[i]);
    for (int j = 0; j < a; ++j) sum = sum + magnitude(d.Tdual[i * m + A[j]]) * lA[j];
    for (int k = 0; k < nu; ++k) sum = sum + magnitude(d.M[i * nu + k]) * D_work[k];
    const T e = factor * sum;
    const bool clear = in_A[i] != 0 ? magnitude(s[i]) + e < tol : -tol < s[i] - e;
    if (!clear) return false; // (a bound that is not a number is not clear either)
  }
  return true;
}

/// A remedy beyond the seed, polish (hildreth_view::polish_rounds > 0), after the sweeps: the
/// rows with lambda_i > 0 are a guess of the active set. An independent subset A of them (an LDL'
/// of T_AA, largest lambda first; a row whose pivot is at most polish_pivot T_ii depends on the
/// earlier ones and is left out) gives lambda_A from T_AA lambda_A = -K_A. The answer is kept when
/// it is a KKT point of the dual within kkt_tolerance, as computed in T: lambda_A >= 0, the
/// slack T(i,A) lambda_A + K_i of every row of A within the tolerance of 0, and of every other
/// row above -kkt_tolerance (the slack is gamma_i - M_i dU: the primal rows), and, in a type that
/// rounds relative to a value's size, clear of the roundings (polish_clear_of_rounding; where it
/// is not, the polish gives up). Otherwise one change makes the next round's guess: the most
/// negative multiplier leaves A, or else the most violated row joins it (when neither exists, a
/// row of A is not tight: the polish gives up).
/// After polish_rounds rounds without a KKT point the sweeps' lambda stays. Divides: once an entry
/// of L (for every candidate row, kept or left out) and once a row of A in each solve, each round.
template <class T, class Trace>
bool hildreth_polish(const hildreth_view<T>& d, const hildreth_buffers<T>& b, Trace& trace) {
  using traits = scalar_traits<T>;
  using acc_t = typename traits::accumulator;
  const int m = d.dims.m;
  const int nu = d.dims.nu;
  const T zero = T(0);
  const T* const Tm = d.Tdual;
  T* const L = b.polish_work; // row-major nu x nu, unit lower triangle below the diagonal
  T* const D = L + nu * nu;
  T* const y = D + nu;
  T* const lA = y + nu;
  T* const s = lA + nu;
  int* const guess = b.polish_rows; // m (the first guess), later at most nu + 1
  int* const A = guess + m + nu;
  int* const next = A + nu;        // m + nu
  int* const in_A = next + m + nu; // m: 1 for the rows of A while the slacks are computed
  for (int i = 0; i < m; ++i) in_A[i] = 0;
  // the first guess: rows with lambda > 0, largest first (insertion sort)
  int ng = 0;
  for (int i = 0; i < m; ++i) {
    if (!(zero < b.lambda[i])) continue;
    int k = ng++;
    while (k > 0 && b.lambda[guess[k - 1]] < b.lambda[i]) {
      guess[k] = guess[k - 1];
      --k;
    }
    guess[k] = i;
  }
  for (int round = 0; round < d.polish_rounds; ++round) {
    int a = 0;
    for (int k = 0; k < ng && a < nu; ++k) {
      const int c = guess[k];
      // L y = T(A, c); the new row of L, l_j = y_j / D_j (in place, where it would go); the
      // pivot T_cc - sum_j l_j y_j
      T* const row = L + a * nu;
      for (int j = 0; j < a; ++j) {
        acc_t acc = traits::zero_accumulator();
        for (int l = 0; l < j; ++l) traits::mac(acc, -L[j * nu + l], y[l]);
        y[j] = traits::round(acc) + Tm[A[j] * m + c];
        row[j] = y[j] / D[j];
        trace.value(quantity::polish, row[j]);
      }
      acc_t acc = traits::zero_accumulator();
      for (int j = 0; j < a; ++j) traits::mac(acc, -row[j], y[j]);
      const T pivot = traits::round(acc) + Tm[c * m + c];
      trace.value(quantity::polish, pivot);
      if (!(d.polish_pivot * Tm[c * m + c] < pivot)) continue; // depends on the rows of A
      D[a] = pivot;
      A[a++] = c;
    }
    // L D L' lambda_A = -K_A
    for (int j = 0; j < a; ++j) {
      acc_t acc = traits::zero_accumulator();
      for (int l = 0; l < j; ++l) traits::mac(acc, -L[j * nu + l], y[l]);
      y[j] = traits::round(acc) - b.K[A[j]];
      trace.value(quantity::polish, y[j]);
    }
    for (int j = a - 1; j >= 0; --j) {
      acc_t acc = traits::zero_accumulator();
      for (int l = j + 1; l < a; ++l) traits::mac(acc, -L[l * nu + j], lA[l]);
      lA[j] = traits::round(acc) + y[j] / D[j];
      trace.value(quantity::polish, lA[j]);
    }
    // the most negative multiplier of A; the rows of A tight within the tolerance; the most
    // violated other row (a slack that is not a number counts as violated, or as not tight)
    const T tol = d.kkt_tolerance;
    int worst_a = -1;
    for (int j = 0; j < a; ++j)
      if (lA[j] < zero && (worst_a < 0 || lA[j] < lA[worst_a])) worst_a = j;
    bool tight = true;
    int worst_row = -1;
    for (int j = 0; j < a; ++j) in_A[A[j]] = 1;
    // T(:, A) lambda_A column by column (each slack still sums its terms in the order of j)
    acc_t* const sum = b.polish_sums;
    for (int i = 0; i < m; ++i) sum[i] = traits::zero_accumulator();
    for (int j = 0; j < a; ++j) {
      const T* const column = Tm + A[j];
      const T l = lA[j];
      for (int i = 0; i < m; ++i) traits::mac(sum[i], column[i * m], l);
    }
    for (int i = 0; i < m; ++i) {
      s[i] = traits::round(sum[i]) + b.K[i];
      trace.value(quantity::polish, s[i]);
      if (in_A[i] != 0) {
        if (!(-tol < s[i] && s[i] < tol)) tight = false; // the solve did not make it tight
      } else if (!(-tol < s[i]) && (worst_row < 0 || s[i] < s[worst_row])) {
        worst_row = i;
      }
    }
    // (a multiplier that is not a number leaves its own row's slack not a number: not tight)
    const bool kkt_point = worst_a < 0 && worst_row < 0 && tight; // as computed in T
    bool clear = true;
    if constexpr (rounds_relative<T>) {
      if (kkt_point) clear = polish_clear_of_rounding(d, b, A, in_A, lA, a, s, y);
    }
    for (int j = 0; j < a; ++j) in_A[A[j]] = 0;
    if (kkt_point) {
      if (!clear) return false;
      for (int i = 0; i < m; ++i) b.lambda[i] = zero;
      for (int j = 0; j < a; ++j) {
        b.lambda[A[j]] = lA[j];
        trace.value(quantity::lambda, lA[j]);
      }
      return true;
    }
    if (worst_a < 0 && worst_row < 0) return false; // no change would make progress
    // one change a round: the most negative multiplier leaves A, or else the most violated row
    // joins it (first, so that a row of A it depends on is the one left out)
    int nn = 0;
    if (worst_a < 0) next[nn++] = worst_row;
    for (int j = 0; j < a; ++j)
      if (j != worst_a) next[nn++] = A[j];
    for (int k = 0; k < nn; ++k) guess[k] = next[k];
    ng = nn;
  }
  return false;
}

/// Whether the step may end the sweeps once one leaves every lambda_i as it was. A sweep is a
/// function of lambda and g = T lambda alone (and of constants), so such a sweep is repeated, bit
/// for bit, by every sweep after it: the rest of the budget would change nothing, and the step
/// returns what it would have returned after it (the same lambda, dU, status and sweep count;
/// `computed_sweeps` says how many it computed). With the seed's stop test and a tolerance above
/// 0 in T the unchanged sweep already passes it; the shortcut matters where the tolerance
/// rounds to 0 in T (a Q format coarser than the seed's 1e-7: q15.16 on the built-in
/// quadcopter), and with the KKT stop test (a remedy), which an unchanged sweep need not pass.
/// The step knows the sweep changed nothing when the exact sum of the squared
/// changes is 0 in the accumulator: so only in a Q format whose accumulator saturates (a sum of
/// squares that wraps could come back to 0), with a trace that records nothing (a trace sees
/// every sweep) and events that are not counted (the repeats' saturations would be missing
/// from the counts).
template <class T, class Trace>
constexpr bool ends_repeats() {
  if constexpr (scalar_traits<T>::kind != scalar_kind::fixed_point || counts_events<T> ||
                !std::is_same_v<Trace, no_trace>) {
    return false;
  } else if constexpr (requires {
                         typename std::bool_constant<scalar_traits<T>::accumulator_wraps()>;
                       }) {
    return !scalar_traits<T>::accumulator_wraps(); // stated at compile time
  } else {
    return false;
  }
}
template <class T, class Trace>
inline constexpr bool repeats_are_exact = ends_repeats<T, Trace>();

namespace detail {
/// The step once K is known and a row is violated: the sweeps, the polish, dU. Paired: over the
/// pairs of two-sided rows (a remedy; hildreth_view::pair_rows), else the seed's rows; each
/// instance holds only its own code.
template <bool Paired, class T, class Trace>
QMPC_STEP_INLINE inline hildreth_outcome<T> sweeps_and_moves(const hildreth_view<T>& d,
                                                             const hildreth_buffers<T>& b,
                                                             bool warm_start, Trace& trace) {
  const int m = d.dims.m;
  const T zero = T(0);
  if (!warm_start)
    for (int i = 0; i < m; ++i) b.lambda[i] = zero;

  // The data's pointers in locals: stores into the buffers (or an event counter) cannot move
  // them, so the compiler keeps them in registers through the sweeps.
  const T* const Tdual = d.Tdual;
  const T* const neg_diag = d.neg_diag;
  const T* const inv_diag = d.inv_diag;
  T* const lambda = b.lambda;
  const T* const Kv = b.K;
  using traits = scalar_traits<T>;
  using acc_t = typename traits::accumulator;
  acc_t* const g = b.g;
  constexpr bool guarded = accumulator_can_overflow<T>;
  const auto nonzero = [&](const T& v) { return zero < v || v < zero; };
  const auto beyond_guard = [&](const T& v) {
    if constexpr (guarded) return d.lambda_guard < v;
    return false;
  };
  bool incremental = d.update == dual_update::incremental;
  if (incremental) { // g = T lambda for the starting lambda (two-sided: g = pair_T nu)
    for (int k = 0; k < m; ++k) {
      g[k] = traits::zero_accumulator();
      if (warm_start && beyond_guard(lambda[k])) incremental = false;
    }
    // (column by column, skipping the zero multipliers: each g_k still sums its terms in the
    // order of j, so the bits are those of the row-by-row sum)
    if (incremental && warm_start)
      for (int j = 0; j < m; ++j) {
        if (!nonzero(lambda[j])) continue;
        if constexpr (!Paired) {
          for (int k = 0; k < m; ++k) traits::mac(g[k], Tdual[k * m + j], lambda[j]);
        } else { // lambda_j is its pair's nu, or (an opposite row) its negative
          const int u = d.pair_of[j];
          const T v = d.pair_rows[u] == j ? lambda[j] : -lambda[j];
          for (int t = 0; t < d.pairs; ++t) traits::mac(g[t], d.pair_T[t * d.pairs + u], v);
        }
      }
  }

  // T(i,:) lambda: g_i, kept up to date (incremental), or summed afresh (full)
  const auto row_sum = [&](int i) {
    if (incremental) return g[i];
    acc_t acc = traits::zero_accumulator();
    for (int j = 0; j < m; ++j) traits::mac(acc, Tdual[i * m + j], lambda[j]);
    return acc;
  };
  // two-sided rows: T(pair_rows[t],:) lambda = pair_T(t,:) nu, kept up to date or summed afresh
  // (nu_u = lambda_i - lambda_o is exact where one of them is zero, as the sweeps leave them; in
  // a Q format always: both lie in [0, highest])
  const auto pair_sum = [&](int t) {
    if (incremental) return g[t];
    acc_t acc = traits::zero_accumulator();
    for (int u = 0; u < d.pairs; ++u) {
      const int i = d.pair_rows[u];
      const int o = d.partner[i];
      traits::mac(acc, d.pair_T[t * d.pairs + u], o < 0 ? lambda[i] : lambda[i] - lambda[o]);
    }
    return acc;
  };

  // Where w_i >= 0, -(w_i / T_ii) <= 0 and (2.5.58) gives lambda_i = 0: the step sets it without
  // the multiply where that is exact, in a type that states that its product of two values >= 0
  // cannot come out negative (products_keep_sign), with every 1 / T_ii >= 0. Over-relaxation
  // needs the candidate itself.
  bool zero_where_w_nonnegative = !d.relaxed && products_keep_sign<T>();
  for (int i = 0; i < m && zero_where_w_nonnegative; ++i)
    if (inv_diag[i] < zero) zero_where_w_nonnegative = false;

  // two-sided rows (a remedy): the sweeps run over the pairs (hildreth_view::pair_rows)
  const int* const partner = d.partner;
  const int* const pair_rows = d.pair_rows;
  const T* const pair_T = d.pair_T;
  const int mp = d.pairs;
  hildreth_outcome<T> out{hildreth_status::budget_exhausted, 0, zero, false, 0};
  constexpr bool may_end_repeats = repeats_are_exact<T, Trace>;
  // a trace that watches the sweeps sees the multipliers they start from (no_trace has no such
  // member: nothing to compile)
  if constexpr (requires { trace.sweeps_start(lambda, m); }) trace.sweeps_start(lambda, m);
  for (int sweep = 1; sweep <= d.max_sweeps; ++sweep) {
    dot_accumulator<T> norm2; // ||lambda - lambda_prev||^2: each lambda_i changes once a sweep
    if constexpr (!Paired) {
      // lambda_i = next: the stop test's sum, and g = T lambda kept up to date
      const auto update = [&](int i, const T& next) QMPC_STEP_INLINE {
        const T change = next - lambda[i];
        lambda[i] = next;
        trace.value(quantity::lambda, next);
        norm2.add_product(change, change);
        if (incremental && nonzero(change)) {
          if (beyond_guard(next)) {
            incremental = false; // every later w from scratch, as `full` computes it
          } else {
            // within the guard no sum leaves the accumulator: the overflow test can go
            if constexpr (requires(acc_t & a) { traits::mac_in_range(a, change, change); }) {
              for (int k = 0; k < m; ++k) traits::mac_in_range(g[k], Tdual[k * m + i], change);
            } else {
              for (int k = 0; k < m; ++k) traits::mac(g[k], Tdual[k * m + i], change);
            }
          }
        }
      };
      // one row: w = T(i,:) lambda - T_ii lambda_i + K_i;  lambda_i = max(0, -w / T_ii), (2.5.58)
      const auto row_update = [&](int i) QMPC_STEP_INLINE {
        acc_t acc = row_sum(i);
        traits::mac(acc, neg_diag[i], lambda[i]);
        const T w = traits::round(acc) + Kv[i];
        trace.value(quantity::w, w);
        if (zero_where_w_nonnegative && !(w < zero)) {
          update(i, zero); // (2.5.58), as -(w * inv_diag[i]) <= 0 here
          return;
        }
        const T candidate = -(w * inv_diag[i]);
        T next = zero < candidate ? candidate : zero; // (2.5.58)
        if (d.relaxed) {
          const T relaxed = lambda[i] + d.omega * (candidate - lambda[i]);
          next = zero < relaxed ? relaxed : zero;
        }
        update(i, next);
      };
      for (int i = 0; i < m; ++i) row_update(i); // the seed's sweep
    } else {
      // two-sided rows: lambda_i = next, row i pair t's own row or (lower) its opposite; g =
      // pair_T nu gains column t times the change of nu_t (the change, or for the opposite row
      // its negative: exact, both multipliers lie in [0, highest])
      const auto pair_update = [&](int i, int t, bool lower, const T& next) QMPC_STEP_INLINE {
        const T before = lambda[i];
        const T change = next - before;
        lambda[i] = next;
        trace.value(quantity::lambda, next);
        norm2.add_product(change, change);
        if (incremental && nonzero(change)) {
          if (beyond_guard(next)) {
            incremental = false;
          } else {
            const T c = lower ? before - next : change; // exact: both lie in [0, highest]
            if constexpr (requires(acc_t & a) { traits::mac_in_range(a, change, change); }) {
              for (int k = 0; k < mp; ++k) traits::mac_in_range(g[k], pair_T[k * mp + t], c);
            } else {
              for (int k = 0; k < mp; ++k) traits::mac(g[k], pair_T[k * mp + t], c);
            }
          }
        }
      };
      for (int t = 0; t < mp; ++t) {
        const int i = pair_rows[t];
        const int o = partner[i];
        if (o < 0) { // an unpaired row: (2.5.58), as the seed's sweep computes it
          acc_t acc = pair_sum(t);
          traits::mac(acc, neg_diag[i], lambda[i]);
          const T w = traits::round(acc) + Kv[i];
          trace.value(quantity::w, w);
          if (zero_where_w_nonnegative && !(w < zero)) {
            pair_update(i, t, false, zero); // as the seed's sweep: -(w * inv_diag[i]) <= 0
            continue;
          }
          const T candidate = -(w * inv_diag[i]);
          pair_update(i, t, false, zero < candidate ? candidate : zero);
          continue;
        }
        // two-sided rows (a remedy): rows i and o limit M_i dU from both sides, one dual variable
        // nu = lambda_i - lambda_o. With s = T(i,:) lambda - T_ii lambda_i - T_io lambda_o (both
        // rows' own terms out; T_io = -T_ii), w'_i = s + K_i and w'_o = -s + K_o: lambda_i =
        // -w'_i / T_ii where w'_i < 0, else lambda_o = -w'_o / T_oo where w'_o < 0, the other (or
        // both) zero (w'_i + w'_o = gamma_i + gamma_o > 0: at most one of them is negative).
        acc_t acc = pair_sum(t);
        traits::mac(acc, neg_diag[i], lambda[i]);
        traits::mac(acc, pair_T[t * mp + t], lambda[o]);
        const T wi = traits::round(acc) + Kv[i];
        trace.value(quantity::w, wi);
        const T wo = traits::round(negated<T>(acc)) + Kv[o];
        trace.value(quantity::w, wo);
        T next_i = zero, next_o = zero;
        if (wi < zero)
          next_i = -(wi * inv_diag[i]);
        else if (wo < zero)
          next_o = -(wo * inv_diag[o]);
        pair_update(i, t, false, next_i);
        pair_update(o, t, true, next_o);
      }
    }
    out.last_dlambda2 = norm2.result();
    out.sweeps = sweep;
    out.computed_sweeps = sweep;
    trace.value(quantity::dlambda2, out.last_dlambda2);
    trace.sweep_done(sweep, lambda, m, out.last_dlambda2);
    // a trace that watches the sweeps (the verifier's count of sweeps needed) may end them; the
    // status then stays budget_exhausted. no_trace has no such member: nothing to compile.
    if constexpr (requires { trace.stop_requested(); }) {
      if (trace.stop_requested()) break;
    }
    bool stop = out.last_dlambda2 < d.tolerance;
    if (d.stop == stop_rule::kkt) { // every row's slack s = T lambda + K within the tolerance
      const auto optimal = [&](const T& slack, const T& lambda_i) QMPC_STEP_INLINE {
        const T residual = slack < zero ? -slack : (zero < lambda_i ? slack : zero);
        return residual < d.kkt_tolerance;
      };
      stop = true;
      if constexpr (!Paired) {
        for (int i = 0; i < m && stop; ++i)
          stop = optimal(traits::round(row_sum(i)) + Kv[i], lambda[i]);
      } else {
        // an opposite row's slack: -T(i,:) lambda + K_o (the rows in the pairs' order: where a
        // sum saturates, the events counted can differ from a test row by row; the answer cannot)
        for (int t = 0; t < mp && stop; ++t) {
          const int i = pair_rows[t];
          const int o = partner[i];
          const acc_t sum = pair_sum(t);
          stop = optimal(traits::round(sum) + Kv[i], lambda[i]) &&
                 (o < 0 || optimal(traits::round(negated<T>(sum)) + Kv[o], lambda[o]));
        }
      }
    }
    if (stop) {
      out.status = hildreth_status::converged;
      break;
    }
    if constexpr (may_end_repeats) {
      if (norm2.sum().value == 0) { // no lambda_i changed: every later sweep repeats this one
        out.sweeps = d.max_sweeps;
        break;
      }
    }
  }
  if constexpr (divides<T>) {
    if (d.polish_rounds > 0) out.polished = hildreth_polish(d, b, trace);
  }
  // dU = -E^-1 F - E^-1 M' lambda, (2.5.54)
  for (int i = 0; i < computed_moves(d); ++i) {
    const T correction = dot(d.EinvMt + i * m, b.lambda, m);
    trace.value(quantity::correction, correction);
    b.dU[i] = b.x_unc[i] - correction;
    trace.value(quantity::dU, b.dU[i]);
  }
  return out;
}

/// Two-sided rows' sweeps, the instance of their own.
template <class T, class Trace>
hildreth_outcome<T> two_sided_sweeps(const hildreth_view<T>& d, const hildreth_buffers<T>& b,
                                     bool warm_start, Trace& trace) {
  return sweeps_and_moves<true>(d, b, warm_start, trace);
}
} // namespace detail

/// One QP: Hildreth's sweeps from lambda = 0 (or, with warm_start, from the buffers' lambda).
template <class T, class Trace, step_rows Rows = step_rows::any>
hildreth_outcome<T> hildreth_step(const hildreth_view<T>& d, const hildreth_buffers<T>& b,
                                  const T* x, const T* r, const T* u_prev, bool warm_start,
                                  Trace& trace) {
  static_assert(has_scalar_traits<T>,
                "qmpc: the controller runs on a type with a qmpc::scalar_traits<T> "
                "specialisation (see numerics/scalar_traits.hpp); this type has none");
  static_assert(scalar<T>, "qmpc: scalar_traits<T> lacks a member the `scalar` concept requires "
                           "(see numerics/scalar_traits.hpp)");
  const int nu = d.dims.nu;
  const int m = d.dims.m;
  const int nx = d.dims.nx();
  const int q = d.dims.q;
  const int p = d.dims.p;
  const T zero = T(0);

  // x_unc = Kx x + Kr r = -E^-1 F, (2.5.54) with lambda = 0
  for (int i = 0; i < nu; ++i) {
    b.x_unc[i] = dot_accumulator<T>().add(d.Kx + i * nx, x, nx).add(d.Kr + i * q, r, q).result();
    trace.value(quantity::x_unc, b.x_unc[i]);
  }
  // K = gamma - M x_unc, (2.5.57): row i is violated by the unconstrained optimum exactly when
  // K_i < 0
  bool violated = false;
  for (int i = 0; i < m; ++i) {
    const T gamma_i =
        dot_accumulator<T>().add(d.Gu + i * p, u_prev, p).add(d.Gx + i * nx, x, nx).result() +
        d.g0[i];
    trace.value(quantity::gamma, gamma_i);
    const T m_x = dot(d.M + i * nu, b.x_unc, nu);
    trace.value(quantity::m_x_unc, m_x);
    b.K[i] = gamma_i - m_x;
    trace.value(quantity::K, b.K[i]);
    if (b.K[i] < zero) violated = true;
  }
  if (!violated) {
    for (int i = 0; i < computed_moves(d); ++i) {
      b.dU[i] = b.x_unc[i];
      trace.value(quantity::dU, b.dU[i]);
    }
    for (int i = 0; i < m; ++i) b.lambda[i] = zero;
    return {hildreth_status::unconstrained_optimal, 0, zero, false, 0};
  }
  if constexpr (Rows == step_rows::any) {
    if (d.partner != nullptr) return detail::two_sided_sweeps(d, b, warm_start, trace);
  }
  return detail::sweeps_and_moves<false>(d, b, warm_start, trace);
}

/// The step without diagnostics: what a target runs.
template <class T>
hildreth_outcome<T> hildreth_step(const hildreth_view<T>& d, const hildreth_buffers<T>& b,
                                  const T* x, const T* r, const T* u_prev, bool warm_start) {
  no_trace none;
  return hildreth_step(d, b, x, r, u_prev, warm_start, none);
}

} // namespace qmpc
