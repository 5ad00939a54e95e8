// The bounds of a certificate (certificate.hpp). Notation: the step in the format computes,
// for inputs v = (x, r, u(k-1)) in the envelope, x_unc = Kx x + Kr r, gamma = Gu u + Gx x + g0,
// K = gamma - M x_unc, then sweeps over the rows: w_i = round(sum_j T_ij lambda_j - T_ii
// lambda_i) + K_i, lambda_i = max(0, -round(w_i / T_ii)), and finally dU = x_unc - E^-1 M'
// lambda. Every sum of products is exact in the accumulator and rounded once; every addition
// of two values is exact; every rounding is monotone and off by at most e (half an LSB, or one
// for floor). Data with a tilde are the rounded values the step runs.
//
// In binary floating point every operation rounds: |fl(z) - z| <= u |z| + eta (u = 2^-p, eta
// half the smallest subnormal), and a sum of N products summed in order is off by at most
// gamma_N sum |a_j b_j| + N eta (1 + gamma_N), gamma_N = N u / (1 - N u) (the recursive-sum
// bound; a fused multiply-add rounds less and stays inside it). This is IEEE arithmetic with
// gradual underflow and no excess precision: flush-to-zero or denormals-are-zero (fast-math
// settings of some targets) make the absolute error up to 2^emin, which eta does not cover, so
// the certificate states the assumption. So each bound below carries that
// error where the Q format has its one rounding, and the dual bound's rounding terms grow with
// S = gamma' lambda: they are evaluated at S_bar, which the induction over the updates allows
// (every earlier iterate has S <= S_bar). With the incremental update the row sums g = T~ lambda
// are running sums of every change so far, so their error grows with the number of updates
// (binary_g_error).
#include <qmpc/proofs/certificate.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace qmpc::proofs {
namespace {

// An affine function of the inputs plus an error of at most `err` either way.
struct affine {
  rational c0;
  std::vector<rational> c;
  rational err;
};

interval range_of(const affine& a, const std::vector<interval>& vars) {
  interval out{a.c0 - a.err, a.c0 + a.err};
  for (std::size_t j = 0; j < a.c.size(); ++j) {
    const rational& c = a.c[j];
    if (c > 0) {
      out.lo += c * vars[j].lo;
      out.hi += c * vars[j].hi;
    } else if (c < 0) {
      out.lo += c * vars[j].hi;
      out.hi += c * vars[j].lo;
    }
  }
  return out;
}

// The largest |partial sum| of sum_j c_j v_j in any order: sum_j |c_j| max |v_j|.
rational partial_sums(const std::vector<rational>& c, const std::vector<interval>& vars) {
  rational s = 0;
  for (std::size_t j = 0; j < c.size(); ++j)
    if (c[j] != 0) s += abs_of(c[j]) * vars[j].max_abs();
  return s;
}

interval rounded(const qformat_exact& f, const interval& v) {
  return {f.round(v.lo), f.round(v.hi)};
}

// The grid values of the format inside [lo, hi] (an exact sum of grid values lies on it).
interval on_grid(const qformat_exact& f, const interval& v) {
  const rational s = pow2(f.fraction_bits);
  return {rational(ceil_of(v.lo * s)) / s, rational(floor_of(v.hi * s)) / s};
}

class deriver {
public:
  deriver(const step_data& d)
      : d_(d), f_(d.format), e_(f_.rounding_error()), u_(f_.unit_roundoff()), bin_(f_.binary()) {
    validate();
  }

  derivation run(const dual_choice& choice) {
    prepare();
    dual(choice);
    if (out_.dual.closes) after_dual();
    verdict();
    return std::move(out_);
  }

  // the dual bound's constants with S_bar left open, for the numerical search
  void prepare() {
    before_sweeps();
    exact_problem();
    dual_setup();
  }
  [[nodiscard]] bool closes_at(const dual_choice& choice) {
    dual(choice);
    return out_.dual.closes;
  }
  [[nodiscard]] const dual_constants& constants() const { return out_.dual; }
  [[nodiscard]] bool slater() const { return slater_; }
  [[nodiscard]] bool binary() const { return bin_; }

  // Rows whose rows of M are equal or opposite (a limit pair, or a move's limit that a u limit
  // repeats) enter lambda'T lambda and lambda'T~ lambda only through nu_c = sum over the class
  // of +-lambda_i, when T~ keeps the exact data's relation (row i of T~ is +-row c: rounding to
  // nearest is odd away from ties, so a pair's rounded rows are usually opposite; the exact
  // check below decides). Then lambda'(T~ - t T) lambda =
  // nu'(T~ - t T)_c nu and S >= sum_i gamma_lo_i lambda_i >= sum_c W_c |nu_c| >= ||W nu||_2,
  // W_c the smallest gamma_lo of the class: the test runs on the classes, with W in place of G.
  // Without the relation each row is its own class.
  void reduce_rows() {
    const int m = d_.m, nu = d_.nu;
    class_rep_.clear();
    class_of_.assign(static_cast<std::size_t>(m), 0);
    class_sign_.assign(static_cast<std::size_t>(m), 1);
    for (int i = 0; i < m; ++i) {
      int found = -1, sign = 1;
      for (std::size_t c = 0; c < class_rep_.size() && found < 0; ++c) {
        const int r = class_rep_[c];
        bool same = true, opposite = true;
        for (int k = 0; k < nu; ++k) {
          same = same && d_.M(i, k) == d_.M(r, k);
          opposite = opposite && d_.M(i, k) == -d_.M(r, k);
        }
        if (same || opposite) {
          found = static_cast<int>(c);
          sign = same ? 1 : -1;
        }
      }
      if (found < 0) {
        found = static_cast<int>(class_rep_.size());
        class_rep_.push_back(i);
      }
      class_of_[static_cast<std::size_t>(i)] = found;
      class_sign_[static_cast<std::size_t>(i)] = sign;
    }
    bool consistent = true;
    for (int i = 0; i < m && consistent; ++i) {
      const int r = class_rep_[static_cast<std::size_t>(class_of_[static_cast<std::size_t>(i)])];
      const int si = class_sign_[static_cast<std::size_t>(i)];
      for (int j = 0; j < m && consistent; ++j) consistent = d_.Tdual(i, j) == si * d_.Tdual(r, j);
    }
    if (!consistent) {
      class_rep_.resize(static_cast<std::size_t>(m));
      for (int i = 0; i < m; ++i) {
        class_rep_[static_cast<std::size_t>(i)] = i;
        class_of_[static_cast<std::size_t>(i)] = i;
        class_sign_[static_cast<std::size_t>(i)] = 1;
      }
    }
    class_weight_.assign(class_rep_.size(), rational(-1));
    for (int i = 0; i < m; ++i) {
      rational& w = class_weight_[static_cast<std::size_t>(class_of_[static_cast<std::size_t>(i)])];
      const rational& g = out_.dual.gamma_lo[static_cast<std::size_t>(i)];
      if (w < 0 || g < w) w = g;
    }
  }

  // Whether T~ - t T + beta W^2 on the classes (reduce_rows) is positive definite: each entry
  // rounded down to 2^-64 (R = A - A_r has 0 <= R_ij < 2^-64, so ||R||_2 < m 2^-64) and A_r - m
  // 2^-64 I tested by an exact LDL'. The last answer is kept: the search asks again at each S_bar.
  [[nodiscard]] bool semidefinite_holds(const rational& t, const rational& beta) {
    if (psd_cache_ && psd_cache_->t == t && psd_cache_->beta == beta) return psd_cache_->holds;
    const int m = static_cast<int>(class_rep_.size());
    constexpr int bits = 64;
    rmatrix a(m, m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j <= i; ++j) {
        const int ri = class_rep_[static_cast<std::size_t>(i)];
        const int rj = class_rep_[static_cast<std::size_t>(j)];
        rational v = d_.Tdual(ri, rj) - t * T_(ri, rj);
        if (i == j) {
          const rational& g = class_weight_[static_cast<std::size_t>(i)];
          v += beta * g * g;
        }
        a(i, j) = round_down(v, bits);
        a(j, i) = a(i, j);
      }
    for (int i = 0; i < m; ++i) a(i, i) -= m * pow2(-bits);
    psd_cache_ = psd_answer{t, beta, positive_definite(a)};
    return psd_cache_->holds;
  }

  // The smallest beta (in doubles, by bisection on a Cholesky factorisation) with T~ - t T +
  // beta W^2 positive definite on the classes, then a dyadic value above it that the exact test
  // proves.
  [[nodiscard]] std::optional<rational> propose_beta(const rational& t) {
    const int m = static_cast<int>(class_rep_.size());
    std::vector<double> base(static_cast<std::size_t>(m * m)), g2(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) {
      const double g = to_double(class_weight_[static_cast<std::size_t>(i)]);
      g2[static_cast<std::size_t>(i)] = g * g;
      const int ri = class_rep_[static_cast<std::size_t>(i)];
      for (int j = 0; j < m; ++j) {
        const int rj = class_rep_[static_cast<std::size_t>(j)];
        base[static_cast<std::size_t>(i * m + j)] = to_double(d_.Tdual(ri, rj) - t * T_(ri, rj));
      }
    }
    const auto definite = [&](double beta) {
      std::vector<double> a = base;
      for (int i = 0; i < m; ++i)
        a[static_cast<std::size_t>(i * m + i)] += beta * g2[static_cast<std::size_t>(i)];
      for (int k = 0; k < m; ++k) {
        const double pivot = a[static_cast<std::size_t>(k * m + k)];
        if (!(pivot > 0)) return false;
        for (int i = k + 1; i < m; ++i) {
          const double f = a[static_cast<std::size_t>(i * m + k)] / pivot;
          for (int j = k; j < m; ++j)
            a[static_cast<std::size_t>(i * m + j)] -= f * a[static_cast<std::size_t>(k * m + j)];
        }
      }
      return true;
    };
    double hi = 1e-12;
    while (!definite(hi)) {
      hi *= 2;
      if (hi > 1e6) return std::nullopt;
    }
    double lo = 0;
    for (int it = 0; it < 60 && hi - lo > 1e-9 * hi; ++it) {
      const double mid = (lo + hi) / 2;
      (definite(mid) ? hi : lo) = mid;
    }
    for (const double margin : {1.001, 1.01, 1.1, 2.0}) {
      const rational beta = round_up(rational(hi * margin + 1e-300), 48);
      if (semidefinite_holds(t, beta)) return beta;
    }
    return std::nullopt;
  }

private:
  // binary floating point: one rounding of a value of magnitude at most x
  [[nodiscard]] rational one(const rational& x) const { return u_ * x + e_; }
  // (the binary error terms are rounded up to dyadic values of 2^-64: upper bounds that keep
  // the exact arithmetic's denominators short)
  [[nodiscard]] rational gamma_n(int n) const {
    const rational nu = n * u_;
    return round_up(rational(nu / (1 - nu)), 64);
  }
  // binary floating point: a sum of `terms` products, summed in order, whose |products| sum to
  // at most abs_sum
  [[nodiscard]] rational dot_error(int terms, const rational& abs_sum) const {
    const rational g = gamma_n(terms);
    return g * abs_sum + terms * e_ * (1 + g);
  }
  static interval widen(const interval& v, const rational& by) { return {v.lo - by, v.hi + by}; }
  // the stored result of a sum of products whose exact value lies in v: one rounding (Q
  // format, monotone) or the recursive sum's error (binary)
  [[nodiscard]] interval summed(const interval& v, int terms, const rational& abs_sum) const {
    return bin_ ? widen(v, dot_error(terms, abs_sum)) : rounded(f_, v);
  }
  // the largest |partial sum| of that sum (its accumulator)
  [[nodiscard]] rational accumulated(int terms, const rational& abs_sum) const {
    return bin_ ? rational(abs_sum + dot_error(terms, abs_sum)) : abs_sum;
  }
  // the stored result of adding two stored values whose exact sum lies in v: exact in a Q
  // format, one rounding in binary
  [[nodiscard]] interval added(const interval& v) const {
    return bin_ ? widen(v, one(v.max_abs())) : v;
  }

  [[nodiscard]] int var_x(int j) const { return j; }
  [[nodiscard]] int var_r(int j) const { return d_.n + d_.q + j; }
  [[nodiscard]] int var_u(int j) const { return d_.n + 2 * d_.q + j; }
  [[nodiscard]] int vars() const { return d_.n + 2 * d_.q + d_.p; }
  [[nodiscard]] int nx() const { return d_.n + d_.q; }

  void validate() const {
    const auto shape = [](const rmatrix& a, int r, int c, const char* what) {
      if (a.rows != r || a.cols != c || a.v.size() != static_cast<std::size_t>(r * c))
        throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(r) + " x " +
                                    std::to_string(c));
    };
    const int n = d_.n, q = d_.q, p = d_.p, nu = d_.nu, m = d_.m;
    if (n < 1 || q < 1 || p < 1 || nu < 1 || m < 1 || nu % p != 0 || d_.max_sweeps < 1)
      throw std::invalid_argument("dims: n, q, p, nu, m and max_sweeps must be positive");
    if (const auto most = largest_budget(d_); most && d_.max_sweeps > *most)
      throw std::invalid_argument("step.max_sweeps: expected at most " + std::to_string(*most) +
                                  " sweeps in " + f_.name() +
                                  " (beyond, the budget's updates times the unit roundoff "
                                  "reach 1/2, where the rounding bounds fail), found " +
                                  std::to_string(d_.max_sweeps));
    shape(d_.C, q, n, "exact.C");
    shape(d_.E, nu, nu, "exact.E");
    shape(d_.Fx, nu, n + q, "exact.Fx");
    shape(d_.Fr, nu, q, "exact.Fr");
    shape(d_.M, m, nu, "exact.M");
    shape(d_.g0, m, 1, "exact.g0");
    shape(d_.Gu, m, p, "exact.Gu");
    shape(d_.Gx, m, n + q, "exact.Gx");
    shape(d_.Cm, q, n, "rounded.Cm");
    shape(d_.Kx, nu, n + q, "rounded.Kx");
    shape(d_.Kr, nu, q, "rounded.Kr");
    shape(d_.Mr, m, nu, "rounded.M");
    shape(d_.g0r, m, 1, "rounded.g0");
    shape(d_.Gur, m, p, "rounded.Gu");
    shape(d_.Gxr, m, n + q, "rounded.Gx");
    shape(d_.Tdual, m, m, "rounded.Tdual");
    shape(d_.neg_diag, m, 1, "rounded.neg_diag");
    shape(d_.inv_diag, m, 1, "rounded.inv_diag");
    shape(d_.EinvMt, nu, m, "rounded.EinvMt");
    if (d_.xm.size() != static_cast<std::size_t>(n) ||
        d_.dx.size() != static_cast<std::size_t>(n) || d_.r.size() != static_cast<std::size_t>(q) ||
        d_.u_prev.size() != static_cast<std::size_t>(p))
      throw std::invalid_argument("envelope: expected boxes of n, n, q and p entries");
    for (const auto* b : {&d_.xm, &d_.dx, &d_.r, &d_.u_prev})
      for (const interval& i : *b)
        if (i.hi < i.lo) throw std::invalid_argument("envelope: a box with min above max");
    for (int i = 0; i < m; ++i) {
      if (!(d_.Tdual(i, i) > 0))
        throw std::invalid_argument("rounded.Tdual: diagonal entry " + std::to_string(i + 1) +
                                    " is not positive");
      if (!(d_.inv_diag(i, 0) > 0))
        throw std::invalid_argument("rounded.inv_diag: entry " + std::to_string(i + 1) +
                                    " is not positive");
      for (int j = 0; j < i; ++j)
        if (d_.Tdual(i, j) != d_.Tdual(j, i))
          throw std::invalid_argument("rounded.Tdual: not symmetric at (" + std::to_string(i + 1) +
                                      ", " + std::to_string(j + 1) + ")");
    }
  }

  void add(const char* what, int index, bool every_sweep, const interval& v,
           std::optional<rational> acc, const char* argument) {
    out_.bounds.push_back({what, index, every_sweep, v, std::move(acc), argument});
  }

  // x, x_unc, gamma, M x_unc and K: affine ranges over the box
  void before_sweeps() {
    const int n = d_.n, q = d_.q, p = d_.p, nu = d_.nu, m = d_.m;
    vars_.assign(static_cast<std::size_t>(vars()), {});
    for (int i = 0; i < n; ++i) {
      vars_[static_cast<std::size_t>(var_x(i))] = d_.dx[static_cast<std::size_t>(i)];
      add("x", i, false, d_.dx[static_cast<std::size_t>(i)], std::nullopt,
          "input box: xm(k) - xm(k-1) of two values rounded into the format");
    }
    for (int i = 0; i < q; ++i) { // y = round(Cm xm)
      affine y{0, std::vector<rational>(static_cast<std::size_t>(n)), 0};
      for (int j = 0; j < n; ++j) y.c[static_cast<std::size_t>(j)] = d_.Cm(i, j);
      const rational ps = partial_sums(y.c, d_.xm);
      const interval v = summed(range_of(y, d_.xm), n, ps);
      vars_[static_cast<std::size_t>(var_x(n + i))] = v;
      add("x", n + i, false, v, accumulated(n, ps), "affine range over the box");
    }
    for (int j = 0; j < q; ++j)
      vars_[static_cast<std::size_t>(var_r(j))] = d_.r[static_cast<std::size_t>(j)];
    for (int j = 0; j < p; ++j)
      vars_[static_cast<std::size_t>(var_u(j))] = d_.u_prev[static_cast<std::size_t>(j)];

    const auto blank = [&] {
      return affine{0, std::vector<rational>(static_cast<std::size_t>(vars())), 0};
    };
    xu_.assign(static_cast<std::size_t>(nu), blank());
    xu_range_.resize(static_cast<std::size_t>(nu));
    for (int i = 0; i < nu; ++i) { // x_unc = round(Kx x + Kr r)
      affine& a = xu_[static_cast<std::size_t>(i)];
      for (int j = 0; j < nx(); ++j) a.c[static_cast<std::size_t>(var_x(j))] = d_.Kx(i, j);
      for (int j = 0; j < q; ++j) a.c[static_cast<std::size_t>(var_r(j))] = d_.Kr(i, j);
      const rational ps = partial_sums(a.c, vars_);
      xu_range_[static_cast<std::size_t>(i)] = summed(range_of(a, vars_), nx() + q, ps);
      add("x_unc", i, false, xu_range_[static_cast<std::size_t>(i)], accumulated(nx() + q, ps),
          "affine range over the box");
      // the stored x_unc is the affine value plus one rounding (binary: the sum's error)
      a.err = bin_ ? dot_error(nx() + q, ps) : e_;
    }
    k_.assign(static_cast<std::size_t>(m), blank());
    k_range_.resize(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) {
      affine gs = blank(); // round(Gu u + Gx x), then + g0
      for (int j = 0; j < nx(); ++j) gs.c[static_cast<std::size_t>(var_x(j))] = d_.Gxr(i, j);
      for (int j = 0; j < p; ++j) gs.c[static_cast<std::size_t>(var_u(j))] = d_.Gur(i, j);
      const rational gps = partial_sums(gs.c, vars_);
      const interval gsum = summed(range_of(gs, vars_), nx() + p, gps);
      add("gamma sum", i, false, gsum, accumulated(nx() + p, gps), "affine range over the box");
      const interval gamma = added({gsum.lo + d_.g0r(i, 0), gsum.hi + d_.g0r(i, 0)});
      add("gamma", i, false, gamma, std::nullopt, "affine range over the box");
      affine mx = blank(); // round(M x_unc)
      std::vector<interval> xu_stored = xu_range_;
      std::vector<rational> mrow(static_cast<std::size_t>(nu));
      for (int k = 0; k < nu; ++k) {
        const rational& mik = d_.Mr(i, k);
        mrow[static_cast<std::size_t>(k)] = mik;
        if (mik == 0) continue;
        const affine& a = xu_[static_cast<std::size_t>(k)];
        for (std::size_t j = 0; j < a.c.size(); ++j) mx.c[j] += mik * a.c[j];
        mx.err += abs_of(mik) * a.err;
      }
      const rational mps = partial_sums(mrow, xu_stored);
      if (bin_) mx.err += dot_error(nu, mps); // the sum's own error (a Q format rounds below)
      const interval mxr = bin_ ? range_of(mx, vars_) : rounded(f_, range_of(mx, vars_));
      add("M x_unc", i, false, mxr, accumulated(nu, mps), "affine range over the box");
      affine& K = k_[static_cast<std::size_t>(i)]; // gamma - M x_unc, exact subtraction
      K.c0 = d_.g0r(i, 0);
      for (std::size_t j = 0; j < K.c.size(); ++j) K.c[j] = gs.c[j] - mx.c[j];
      interval kr;
      if (bin_) { // gamma's sum, gamma's addition, M x_unc, and K's own subtraction round
        K.err = dot_error(nx() + p, gps) + one(gamma.max_abs()) + mx.err;
        const rational own = one(range_of(K, vars_).max_abs());
        K.err += own;
        kr = range_of(K, vars_);
        kr.lo = max_of(kr.lo, rational(gamma.lo - mxr.hi - own));
        kr.hi = min_of(kr.hi, rational(gamma.hi - mxr.lo + own));
      } else {
        K.err = e_ + mx.err + e_;
        kr = on_grid(f_, range_of(K, vars_));
        kr.lo = max_of(kr.lo, gamma.lo - mxr.hi);
        kr.hi = min_of(kr.hi, gamma.hi - mxr.lo);
      }
      k_range_[static_cast<std::size_t>(i)] = kr;
      add("K", i, false, kr, std::nullopt, "affine range over the box");
    }
  }

  // The exact problem at the same inputs: H = E^-1, T = M H M', K = gamma + M H F, and the
  // defects of the rounded data against it.
  void exact_problem() {
    const int nu = d_.nu, m = d_.m, q = d_.q, p = d_.p;
    if (!positive_definite(d_.E)) throw std::invalid_argument("exact.E: not positive definite");
    H_ = inverse(d_.E);
    const rmatrix& H = H_;
    HMt_ = multiply(H, transpose(d_.M));
    T_ = multiply(d_.M, HMt_);
    const rmatrix HFx = multiply(H, d_.Fx);
    const rmatrix HFr = multiply(H, d_.Fr);
    const auto affine_of = [&](const rmatrix& ax, const rmatrix& ar, int row) {
      affine a{0, std::vector<rational>(static_cast<std::size_t>(vars())), 0};
      for (int j = 0; j < nx(); ++j) a.c[static_cast<std::size_t>(var_x(j))] = ax(row, j);
      for (int j = 0; j < q; ++j) a.c[static_cast<std::size_t>(var_r(j))] = ar(row, j);
      return range_of(a, vars_);
    };
    hf_range_.clear();
    xu_defect_.clear();
    for (int k = 0; k < nu; ++k) {
      hf_range_.push_back(affine_of(HFx, HFr, k));
      // x_unc~ - (-H F): the rounded gains' defect over the box
      affine a{0, std::vector<rational>(static_cast<std::size_t>(vars())), 0};
      for (int j = 0; j < nx(); ++j)
        a.c[static_cast<std::size_t>(var_x(j))] = d_.Kx(k, j) + HFx(k, j);
      for (int j = 0; j < q; ++j) a.c[static_cast<std::size_t>(var_r(j))] = d_.Kr(k, j) + HFr(k, j);
      xu_defect_.push_back(range_of(a, vars_).max_abs());
    }
    const rmatrix MHFx = multiply(d_.M, HFx), MHFr = multiply(d_.M, HFr);
    mhf_range_.clear();
    for (int i = 0; i < m; ++i) mhf_range_.push_back(affine_of(MHFx, MHFr, i));
    dual_constants& c = out_.dual;
    c.gamma_lo.resize(static_cast<std::size_t>(m));
    c.gamma_hi.resize(static_cast<std::size_t>(m));
    k_defect_.resize(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) {
      affine g{d_.g0(i, 0), std::vector<rational>(static_cast<std::size_t>(vars())), 0};
      for (int j = 0; j < nx(); ++j) g.c[static_cast<std::size_t>(var_x(j))] = d_.Gx(i, j);
      for (int j = 0; j < p; ++j) g.c[static_cast<std::size_t>(var_u(j))] = d_.Gu(i, j);
      const interval gr = range_of(g, vars_);
      c.gamma_lo[static_cast<std::size_t>(i)] = gr.lo;
      c.gamma_hi[static_cast<std::size_t>(i)] = gr.hi;
      affine diff = k_[static_cast<std::size_t>(i)]; // K~ - K, K = gamma + M H (Fx x + Fr r)
      diff.c0 -= g.c0;
      for (std::size_t j = 0; j < diff.c.size(); ++j) diff.c[j] -= g.c[j];
      for (int k = 0; k < nu; ++k) {
        const rational& mik = d_.M(i, k);
        if (mik == 0) continue;
        for (int j = 0; j < nx(); ++j)
          diff.c[static_cast<std::size_t>(var_x(j))] -= mik * HFx(k, j);
        for (int j = 0; j < q; ++j) diff.c[static_cast<std::size_t>(var_r(j))] -= mik * HFr(k, j);
      }
      k_defect_[static_cast<std::size_t>(i)] = range_of(diff, vars_).max_abs();
    }
    phi_max_ = max_dual_offset(H);
  }

  // max over the box of 1/2 F' H F, F = Fx x + Fr r: a convex quadratic of (x, r), so its
  // maximum is at a vertex; P = 1/2 G' H G with G = [Fx Fr] rounded outward to 2^-96 first.
  rational max_dual_offset(const rmatrix& H) const {
    const int nx_ = nx(), q = d_.q, nv = nx_ + q;
    rmatrix G(d_.nu, nv);
    for (int i = 0; i < d_.nu; ++i) {
      for (int j = 0; j < nx_; ++j) G(i, j) = d_.Fx(i, j);
      for (int j = 0; j < q; ++j) G(i, nx_ + j) = d_.Fr(i, j);
    }
    const rmatrix P = multiply(transpose(G), multiply(H, G));
    std::vector<interval> box(static_cast<std::size_t>(nv));
    for (int j = 0; j < nx_; ++j)
      box[static_cast<std::size_t>(j)] = vars_[static_cast<std::size_t>(var_x(j))];
    for (int j = 0; j < q; ++j)
      box[static_cast<std::size_t>(nx_ + j)] = vars_[static_cast<std::size_t>(var_r(j))];
    constexpr int bits = 96;
    rmatrix Pr(nv, nv);
    rational slack = 0;
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) {
        Pr(i, j) = round_down(P(i, j), bits);
        slack += (P(i, j) - Pr(i, j)) * box[static_cast<std::size_t>(i)].max_abs() *
                 box[static_cast<std::size_t>(j)].max_abs();
      }
    rational best = 0;
    if (nv <= 16) {
      best = max_quadratic_at_corners(Pr, box);
    } else { // too many vertices: sum_ij |P_ij| max|v_i| max|v_j|
      for (int i = 0; i < nv; ++i)
        for (int j = 0; j < nv; ++j)
          best += abs_of(Pr(i, j)) * box[static_cast<std::size_t>(i)].max_abs() *
                  box[static_cast<std::size_t>(j)].max_abs();
    }
    return (best + slack) / 2;
  }

  // The constants of each row's update at a given S (see dual()). The exact coordinate
  // minimiser is lambda* = max(0, c*), c* = -w / T~_ii with w = K~_i + sum_(j != i) T~_ij
  // lambda_j; the step computes candidate = -round((w + e1) inv~_i), |e1| <= e + |T~_ii +
  // (-T_ii)~| lambda_i, and |candidate - c*| <= |w| e3 + |e1| (1/T~_ii + e3) + e with
  // e3 = |inv~_i - 1/T~_ii|. The update raises q~ along the coordinate by at most
  //  - interior (lambda* = c* > 0, so |w| = T~_ii lambda*): T~_ii eps^2 / 2;
  //  - clamped (lambda* = 0, w >= 0): nothing when candidate <= 0; otherwise w < |e1| +
  //    e / (1/T~_ii - e3) (= w_small) and the new value is at most eps, so w_small eps +
  //    T~_ii eps^2 / 2.
  struct row_terms {
    rational lambda, delta, candidate, eps;
  };
  row_terms terms(int i, const rational& s) const {
    const std::size_t u = static_cast<std::size_t>(i);
    const rational& tii = d_.Tdual(i, i);
    const rational inv = d_.inv_diag(i, 0);
    const rational curvature = rational(1) / tii;
    const rational e3 = abs_of(inv - curvature);
    const rational di = abs_of(tii + d_.neg_diag(i, 0));
    row_terms t;
    t.lambda = s / out_.dual.gamma_lo[u];
    const rational w_any = k_range_[u].max_abs() + s * row_weight_[u];
    // e1: the computed w against the exact one; ep: the rounding of w inv~ (binary: both
    // grow with the magnitudes, so with S)
    const rational e1 = bin_ ? binary_w_error(i, s) : rational(e_ + di * t.lambda);
    const rational ep = bin_ ? one((w_any + e1) * inv) : e_;
    const rational w_interior = min_of(w_any, rational(tii * t.lambda));
    const rational eps_interior = w_interior * e3 + e1 * (curvature + e3) + ep;
    const rational delta_interior = tii * eps_interior * eps_interior / 2;
    rational w_small = w_any;
    if (bin_) // rounding to nearest keeps the sign: a positive candidate needs a computed w < 0
      w_small = min_of(w_any, e1);
    else if (e3 < curvature)
      w_small = min_of(w_any, rational(e1 + ep / (curvature - e3)));
    const rational eps_clamped = w_small * e3 + e1 * (curvature + e3) + ep;
    const rational delta_clamped = w_small * eps_clamped + tii * eps_clamped * eps_clamped / 2;
    t.delta = max_of(delta_interior, delta_clamped);
    t.candidate = (w_any + e1) * inv + ep; // the largest value an update can store
    t.eps = max_of(eps_interior, eps_clamped);
    return t;
  }

  // Binary floating point, incremental update: E >= |g_i - (T~ lambda)_i| at any update of the
  // budget from lambda = 0, at iterates with gamma' lambda <= s. g_i is a running sum: after
  // update t, g_t = fl(g_(t-1) + p_t), p_t = fl(T~_ij dl_t), dl_t = fl(new - old) the stored
  // change; the exact (T~ lambda)_i after update t, G_t, is the same sum of the exact changes d_t
  // (lambda telescopes from 0), and |G_t| <= B = s max_j |T~_ij| / gamma_lo_j (lambda in P). With
  // pi_t = |p_t - T~_ij d_t| <= u (2 + u) |T~_ij| |d_t| + eta (1 + u) |T~_ij| + eta, the error
  // E_t = g_t - G_t grows by at most pi_t + u |g_(t-1) + p_t| + eta <= pi_t + u (B + E + pi_t) +
  // eta, so over the N <= sweeps m updates E <= (sum pi (1 + u) + N u B + N eta) / (1 - N u).
  // In one sweep each row changes once, from its value in the iterate before the sweep to its
  // value in the iterate after it, both >= 0: sum_j |T~_ij| |d_j| <= 2 B; the budget's sum of
  // |T~_ij| |d_t| is at most 2 sweeps B, and its sum of |T~_ij| at most sweeps sum_j |T~_ij|.
  [[nodiscard]] rational binary_g_error(int i, const rational& s) const {
    const std::size_t u = static_cast<std::size_t>(i);
    const int sweeps = d_.max_sweeps;
    const rational N = rational(sweeps) * d_.m; // (the product may not fit an int)
    const rational B = row_sum_bound(i, s);
    const rational pi = u_ * (2 + u_) * 2 * sweeps * s * row_all_[u] +
                        e_ * (1 + u_) * sweeps * row_abs_[u] + N * e_;
    return round_up(rational((pi * (1 + u_) + N * u_ * B + N * e_) / (1 - N * u_)), 64);
  }
  // |(T~ lambda)_i| at an iterate with gamma' lambda <= s: at most s max_j |T~_ij| / gamma_lo_j
  // and, with the claim ||M' lambda + F||_H <= z_bar (dual_choice), at most sqrt(T_ii) z_bar +
  // |(M H F)_i| + s max_j |T~_ij - T_ij| / gamma_lo_j ((T lambda)_i = M_i H (M' lambda + F) -
  // (M H F)_i).
  [[nodiscard]] rational row_sum_bound(int i, const rational& s) const {
    const std::size_t u = static_cast<std::size_t>(i);
    rational b = s * row_all_[u];
    if (zb_ > 0)
      b = min_of(b,
                 rational(sqrt_up(T_(i, i)) * zb_ + mhf_range_[u].max_abs() + s * row_defect_[u]));
    return b;
  }

  // Binary: the computed acc = fl(g_i + fl(nd_i lambda_i)) (incremental) or the sum of the m + 1
  // products T~_ij lambda_j, then nd_i lambda_i (full), against (T~ lambda)_i + nd_i lambda_i.
  [[nodiscard]] rational binary_acc_error(int i, const rational& s) const {
    const std::size_t u = static_cast<std::size_t>(i);
    const rational lam = s / out_.dual.gamma_lo[u];
    const rational nd = abs_of(d_.neg_diag(i, 0));
    const rational reach = s * row_all_[u]; // sum_j |T~_ij| lambda_j
    if (!d_.incremental) return round_up(dot_error(d_.m + 1, reach + nd * lam), 64);
    const rational sum = row_sum_bound(i, s); // |(T~ lambda)_i|
    const rational g = binary_g_error(i, s);
    return round_up(rational(g + one(nd * lam) + one(sum + g + (1 + u_) * nd * lam + e_)), 64);
  }
  // Binary: the computed w = fl(acc + K~_i) against w = K~_i + sum_(j != i) T~_ij lambda_j.
  [[nodiscard]] rational binary_w_error(int i, const rational& s) const {
    const std::size_t u = static_cast<std::size_t>(i);
    const rational lam = s / out_.dual.gamma_lo[u];
    const rational di = abs_of(d_.Tdual(i, i) + d_.neg_diag(i, 0)) * lam;
    const rational acc = binary_acc_error(i, s);
    return round_up(rational(acc + di + one(k_range_[u].max_abs() + s * row_weight_[u] + di + acc)),
                    64);
  }

  // The dual bound. For the exact problem at these inputs and any lambda >= 0 (weak duality at
  // the Slater point dU = 0, whose slack is gamma > 0):
  //   S = gamma' lambda <= 1/2 F'HF + q(lambda),  q(lambda) = 1/2 lambda'T lambda + lambda'K,
  // since q(lambda) = 1/2 ||M'lambda + F||_H^2 - 1/2 F'HF + S. The step descends the rounded
  // dual q~ (T~, K~) one coordinate at a time, each update raising it over the exact
  // coordinate minimiser's value by a bounded amount, so from lambda = 0 every iterate has q~ <=
  // Q (descent()); and q <= q~ + a S + b S^2 / 2 (the defects of K~ and T~). So every
  // iterate has S <= G(S) = phi + Q + a S + b S^2 / 2 (the entrywise argument). The
  // semidefinite one keeps 1/2 ||M'lambda + F||_H^2 = 1/2 y^2: with T~ - t T + beta W^2
  // positive definite on the classes (reduce_rows), -1/2 lambda'D lambda <= 1/2 (1 - t)
  // lambda'T lambda + 1/2 beta S^2 (||W nu||^2 <= S^2 for lambda >= 0), and lambda'T lambda <= (1 +
  // e) y^2 + (1 + 1/e) 2 phi with e = t / (1 - t) cancels the y^2, so S <= G(S) = phi / t + Q + a S
  // + beta S^2 / 2. Either way G(S) - S is convex: with G(S_bar) < S_bar, {S <= G(S)} is [0, r1]
  // and [r2, inf) with r1 < S_bar < r2. One update moves lambda along a segment of one coordinate
  // on which q~ is convex, so stays below Q, and S moves continuously: it cannot cross (r1, r2). So
  // S <= S_bar at every update of the budget. What does not depend on S_bar: the Slater check and
  // the defects of the rounded data.
  void dual_setup() {
    dual_constants& c = out_.dual;
    const int m = d_.m;
    c.phi_max = phi_max_;
    slater_ = true;
    for (int i = 0; i < m; ++i)
      if (!(c.gamma_lo[static_cast<std::size_t>(i)] > 0)) {
        slater_ = false;
        slater_reason_ = "row " + std::to_string(i + 1) +
                         ": its bound gamma can reach 0 in the envelope, so dU = 0 is no Slater "
                         "point";
        return;
      }
    reduce_rows();
    row_weight_.assign(static_cast<std::size_t>(m), 0);
    row_all_.assign(static_cast<std::size_t>(m), 0);
    row_abs_.assign(static_cast<std::size_t>(m), 0);
    row_defect_.assign(static_cast<std::size_t>(m), 0);
    c.k_defect = 0;
    c.t_defect = 0;
    for (int i = 0; i < m; ++i) {
      const rational& gi = c.gamma_lo[static_cast<std::size_t>(i)];
      c.k_defect = max_of(c.k_defect, k_defect_[static_cast<std::size_t>(i)] / gi);
      for (int j = 0; j < m; ++j) {
        const rational& gj = c.gamma_lo[static_cast<std::size_t>(j)];
        c.t_defect = max_of(c.t_defect, abs_of(d_.Tdual(i, j) - T_(i, j)) / (gi * gj));
        row_all_[static_cast<std::size_t>(i)] = max_of(row_all_[static_cast<std::size_t>(i)],
                                                       round_up(abs_of(d_.Tdual(i, j)) / gj, 64));
        row_abs_[static_cast<std::size_t>(i)] += abs_of(d_.Tdual(i, j));
        row_defect_[static_cast<std::size_t>(i)] =
            max_of(row_defect_[static_cast<std::size_t>(i)],
                   round_up(rational(abs_of(d_.Tdual(i, j) - T_(i, j)) / gj), 64));
        if (j != i)
          row_weight_[static_cast<std::size_t>(i)] =
              max_of(row_weight_[static_cast<std::size_t>(i)], abs_of(d_.Tdual(i, j)) / gj);
      }
    }
  }

  // Q, how far the rounded updates can raise q~ over the budget. One update of row i from o
  // (its value before) to the stored s raises q~ by at most q~(s) - q~(lambda*), lambda* =
  // max(0, c*) the exact coordinate minimiser (q~(lambda*) <= q~(o)), with e1 = e + d_i o
  // (d_i = |T~_ii + (-T_ii)~|), rho = T~_ii |inv~ - 1/T~_ii| < 1:
  //  - interior (lambda* = c* > 0): 1/2 T~_ii eps^2 with |s - c*| <= eps = e + |w| |inv~ -
  //    1/T~_ii| + e1 inv~ = e + rho lambda* + e1 inv~;
  //  - clamped (w >= 0): nothing unless s > 0, and then (w + e1') inv~ < e, so w < e / inv~ +
  //    e1 and s <= e1 inv~ + e: w s + 1/2 T~_ii s^2.
  // lambda* in terms of s: s >= c* - eps, so lambda* <= h(s) = (s + e + e1 inv~) / (1 - rho),
  // and the interior bound is at most 1/2 T~_ii ((e + e1 inv~ + rho s) / (1 - rho))^2. Call F_i
  // the larger of the two, with s standing for lambda* in the row being updated and for the
  // stored value in the rows already updated this sweep: F_i is convex and nondecreasing in (o,
  // s). The rows already updated hold their stored values, the others o; and the point with
  // lambda* in row i lies in {lambda >= 0, gamma_lo' lambda <= S_bar} = P: it is the minimum of
  // q~ along the row from the iterate before (in P by induction), so q~ <= Q on the segment to
  // it, and S cannot cross (r1, r2) there (dual()). So the rises of a sweep up to and including
  // row i's update sum to at most sum_j F_j(o_j, v_j), o the iterate at the end of the sweep
  // before (in P) and v = (s_1 .. s_(i-1), lambda*_i, o_(i+1) .. o_m) (in P: the point above),
  // the rows after i counted with F_j(o_j, o_j) >= 0; and a whole sweep the same with v its
  // last iterate. The maximum of that sum over o, v in P is at vertices (0 and S_bar /
  // gamma_lo_k e_k): the sum at 0 plus the largest rise of one row from 0 to its vertex, twice
  // when o matters (d_i != 0 for some row, and the two vertices may differ). So every partial
  // sum of the budget's rises is at most sweeps times that. Falls back to the per-row bounds of
  // terms() when rho >= 1 somewhere (inv~ > 0 is validate()'s), and in binary floating point,
  // where a row's rounding depends on every multiplier (through g), not on its own alone.
  [[nodiscard]] rational descent(const rational& s_bar) const {
    const int m = d_.m;
    bool vertex = !bin_, uses_old = false;
    for (int i = 0; i < m; ++i) {
      const rational& tii = d_.Tdual(i, i);
      const rational& inv = d_.inv_diag(i, 0);
      if (!(inv > 0) || !(tii * abs_of(inv - rational(1) / tii) < 1)) vertex = false;
      if (tii + d_.neg_diag(i, 0) != 0) uses_old = true;
    }
    if (!vertex) {
      rational sum_delta = 0;
      for (int i = 0; i < m; ++i) sum_delta += terms(i, s_bar).delta;
      return sum_delta * d_.max_sweeps;
    }
    const auto rise = [&](int i, const rational& o, const rational& s) {
      const rational& tii = d_.Tdual(i, i);
      const rational& inv = d_.inv_diag(i, 0);
      const rational rho = tii * abs_of(inv - rational(1) / tii);
      const rational e1 = e_ + abs_of(tii + d_.neg_diag(i, 0)) * o;
      const rational eps = (e_ + rho * s + e1 * inv) / (1 - rho);
      const rational interior = tii * eps * eps / 2;
      const rational s_clamped = e1 * inv + e_;
      const rational clamped = (e_ / inv + e1) * s_clamped + tii * s_clamped * s_clamped / 2;
      return max_of(interior, clamped);
    };
    rational at_zero = 0, largest = 0;
    for (int i = 0; i < m; ++i) {
      const rational base = rise(i, 0, 0);
      const rational vertex_value = s_bar / out_.dual.gamma_lo[static_cast<std::size_t>(i)];
      at_zero += base;
      largest = max_of(largest, rational(rise(i, vertex_value, vertex_value) - base));
    }
    return (at_zero + (uses_old ? 2 : 1) * largest) * d_.max_sweeps;
  }

  void dual(const dual_choice& ch) {
    dual_constants& c = out_.dual;
    const int m = d_.m;
    c.s_bar = ch.s_bar;
    c.split = ch.split;
    c.beta = ch.split != 0 ? ch.beta : rational(0); // the entrywise argument uses none
    c.z_bar = bin_ ? ch.z_bar : rational(0);        // a Q format's rounding needs no claim
    zb_ = c.z_bar;
    c.closes = false;
    if (!slater_) {
      c.reason = slater_reason_;
      return;
    }
    const bool semidefinite = ch.split != 0;
    if (semidefinite) {
      if (!(ch.split > 0 && ch.split <= 1 && ch.beta >= 0)) {
        c.reason = "the semidefinite argument needs 0 < t <= 1 and beta >= 0";
        return;
      }
      if (!semidefinite_holds(ch.split, ch.beta)) {
        c.reason = "T~ - t T + beta W^2 is not positive definite at t = " +
                   std::to_string(to_double(ch.split)) +
                   ", beta = " + std::to_string(to_double(ch.beta));
        return;
      }
    }
    const rational& s_bar = ch.s_bar;
    c.descent = descent(s_bar);
    const rational split = semidefinite ? ch.split : rational(1);
    const rational& quad = semidefinite ? ch.beta : c.t_defect;
    const rational offset = c.phi_max / split;
    const auto G = [&](const rational& y) {
      return offset + c.descent + c.k_defect * y + quad * y * y / 2;
    };
    if (!(G(s_bar) < s_bar)) {
      c.reason = "G(S_bar) = " + std::to_string(to_double(G(s_bar))) +
                 " is not below S_bar = " + std::to_string(to_double(s_bar));
      return;
    }
    c.closes = true;
    // y = ||M'lambda + F||_H: 1/2 y^2 = 1/2 F'HF + q(lambda) - S <= phi + Q + (a - 1) S + 1/2
    // quad S^2 + 1/2 (1 - t) lambda'T lambda (the last term only in the semidefinite argument),
    // and lambda'T lambda <= (y + sqrt(2 phi))^2 <= (1 + e) y^2 + (1 + 1/e) 2 phi; with e =
    // t / (2 - t): y^2 <= 2 r (r phi + Q + tail), r = (2 - t) / t, where tail is the largest
    // value of (a - 1) S + 1/2 quad S^2 on [0, S_bar] (convex: at an end; 0 once the bound
    // closes, since G(S_bar) < S_bar, but computed rather than assumed). t = 1: y^2 <= 2 (phi +
    // Q + tail).
    const rational r = (2 - split) / split;
    const rational tail =
        max_of(rational(0), rational((c.k_defect - 1) * s_bar + quad * s_bar * s_bar / 2));
    z_ = sqrt_up(2 * r * (r * c.phi_max + c.descent + tail));
    c.z = z_;
    if (zb_ > 0 && zb_ < z_) { // the rounding's bounds assumed z_bar
      c.closes = false;
      c.reason = "z = " + std::to_string(to_double(z_)) +
                 " is above the claimed z_bar = " + std::to_string(to_double(zb_));
      return;
    }
    lambda_.resize(static_cast<std::size_t>(m));
    step_.clear();
    for (int i = 0; i < m; ++i) {
      const row_terms t = terms(i, s_bar);
      // one update moves lambda_i to at most lambda_i + (sqrt(T_ii) z - gamma_i + |dT lambda|_i +
      // |dK_i|) / T~_ii + eps: the slack (T lambda + K)_i = M_i H z + gamma_i of the exact
      // problem; over the budget's sweeps from 0, at most sweeps times that
      std::vector<rational> defect(static_cast<std::size_t>(m));
      for (int j = 0; j < m; ++j)
        defect[static_cast<std::size_t>(j)] = abs_of(d_.Tdual(i, j) - T_(i, j));
      const rational rise = sqrt_up(T_(i, i)) * z_ - c.gamma_lo[static_cast<std::size_t>(i)] +
                            weighted(defect) + k_defect_[static_cast<std::size_t>(i)];
      const rational growth = max_of(rational(0), rational(rise / d_.Tdual(i, i))) + t.eps;
      lambda_[static_cast<std::size_t>(i)] =
          min_of(min_of(t.lambda, t.candidate), rational(growth * d_.max_sweeps));
      // and down by at most (sqrt(T_ii) z + gamma_i + ...) / T~_ii + eps: |change| <= step
      const rational fall = sqrt_up(T_(i, i)) * z_ + c.gamma_hi[static_cast<std::size_t>(i)] +
                            weighted(defect) + k_defect_[static_cast<std::size_t>(i)];
      step_.push_back(min_of(lambda_[static_cast<std::size_t>(i)],
                             rational(max_of(growth, rational(fall / d_.Tdual(i, i) + t.eps)))));
    }
  }

  // S_bar max_j a_j / gamma_lo_j for a_j >= 0: a bound on sum_j a_j lambda_j
  [[nodiscard]] rational weighted(const std::vector<rational>& a) const {
    rational w = 0;
    for (std::size_t j = 0; j < a.size(); ++j)
      w = max_of(w, rational(a[j] / out_.dual.gamma_lo[j]));
    return out_.dual.s_bar * w;
  }

  static rational sqrt_up(const rational& x) {
    if (!(x > 0)) return 0;
    rational r = round_up(rational(std::sqrt(to_double(x)) * (1 + 1e-12)), 64);
    while (r * r < x) r = round_up(rational(r * rational(1025, 1024)), 64);
    return r;
  }

  // a sum over lambda >= 0 with coefficients a_j: its positive and negative parts, each the
  // smaller of sum_j a_j lambda_j^max and S_bar max_j a_j / gamma_lo_j
  struct signed_sum {
    rational pos, neg, abs;
  };
  signed_sum over_lambda(const std::vector<rational>& a) const {
    const dual_constants& c = out_.dual;
    rational pos = 0, neg = 0, abs = 0, wpos = 0, wneg = 0, wabs = 0;
    for (std::size_t j = 0; j < a.size(); ++j) {
      const rational& g = c.gamma_lo[j];
      if (a[j] > 0) {
        pos += a[j] * lambda_[j];
        wpos = max_of(wpos, a[j] / g);
      } else if (a[j] < 0) {
        neg -= a[j] * lambda_[j];
        wneg = max_of(wneg, rational(-a[j] / g));
      }
      abs += abs_of(a[j]) * lambda_[j];
      wabs = max_of(wabs, abs_of(a[j]) / g);
    }
    return {min_of(pos, c.s_bar * wpos), min_of(neg, c.s_bar * wneg), min_of(abs, c.s_bar * wabs)};
  }

  void after_dual() {
    const int m = d_.m, nu = d_.nu, p = d_.p;
    const char* dual_arg = "dual bound (Slater point dU = 0) with the rounding of every update";
    const char* from_dual = "from the dual bound: sums over lambda";
    for (int i = 0; i < m; ++i) {
      std::vector<rational> row(static_cast<std::size_t>(m));
      for (int j = 0; j < m; ++j) row[static_cast<std::size_t>(j)] = d_.Tdual(i, j);
      const rational& lam_i = lambda_[static_cast<std::size_t>(i)];
      const rational nd = d_.neg_diag(i, 0);
      // the accumulator: sum_j T_ij lambda_j + (-T_ii) lambda_i, in that order
      const signed_sum all = over_lambda(row);
      const rational acc_max = all.abs + abs_of(nd) * lam_i;
      std::vector<rational> off = row;
      off[static_cast<std::size_t>(i)] = 0;
      const signed_sum offd = over_lambda(off);
      const rational dterm = (d_.Tdual(i, i) + nd) * lam_i;
      interval acc{-offd.neg + min_of(rational(0), dterm), offd.pos + max_of(rational(0), dterm)};
      // (T~ lambda)_i = M_i H z - (M H F)_i + (dT lambda)_i with |M_i H z| <= sqrt(T_ii) z
      std::vector<rational> defect(static_cast<std::size_t>(m));
      for (int j = 0; j < m; ++j)
        defect[static_cast<std::size_t>(j)] = abs_of(d_.Tdual(i, j) - T_(i, j));
      const rational reach =
          sqrt_up(T_(i, i)) * z_ + min_of(weighted(defect), over_lambda(defect).abs);
      const interval& mhf = mhf_range_[static_cast<std::size_t>(i)];
      const rational diag = d_.Tdual(i, i) * lam_i; // the row's own term, taken out
      acc.lo = max_of(acc.lo, rational(-mhf.hi - reach - diag + min_of(rational(0), dterm)));
      acc.hi = min_of(acc.hi, rational(-mhf.lo + reach + max_of(rational(0), dterm)));
      const rational acc_err = bin_ ? binary_acc_error(i, out_.dual.s_bar) : rational(0);
      const interval sum = bin_ ? widen(acc, acc_err) : rounded(f_, acc);
      // binary, incremental: the running sum g_i also takes the products fl(T~_ij dl_j) of
      // every change, each at most |T~_ij| (step_j (1 + u) + eta) (1 + u) + eta
      rational acc_bound = acc_max + acc_err;
      if (bin_ && d_.incremental)
        for (int j = 0; j < m; ++j) {
          const rational dl = step_[static_cast<std::size_t>(j)] * (1 + u_) + e_;
          acc_bound = max_of(acc_bound, rational(abs_of(d_.Tdual(i, j)) * dl * (1 + u_) + e_));
        }
      add("T lambda sum", i, true, sum, acc_bound, from_dual);
      const interval& K = k_range_[static_cast<std::size_t>(i)];
      const interval w = added({sum.lo + K.lo, sum.hi + K.hi});
      add("w", i, true, w, std::nullopt, from_dual);
      const rational inv = d_.inv_diag(i, 0);
      const interval prod{f_.round(w.lo * inv), f_.round(w.hi * inv)};
      add("w / T_ii", i, true, prod, std::nullopt, from_dual);
      add("candidate", i, true, {-prod.hi, -prod.lo}, std::nullopt, from_dual);
      add("lambda", i, true, {0, lam_i}, std::nullopt, dual_arg);
      add("change", i, true,
          added({-step_[static_cast<std::size_t>(i)], step_[static_cast<std::size_t>(i)]}),
          std::nullopt, dual_arg);
    }
    // ||lambda - lambda_prev||^2: each row changes once a sweep, by at most its step (binary:
    // its stored change, rounded, summed with the sum's error)
    rational norm = 0;
    for (int i = 0; i < m; ++i) {
      const rational& st = step_[static_cast<std::size_t>(i)];
      const rational c = bin_ ? rational(st * (1 + u_) + e_) : st;
      norm += c * c;
    }
    if (bin_)
      add("dlambda2", 0, true, {0, norm + dot_error(m, norm)}, accumulated(m, norm), dual_arg);
    else
      add("dlambda2", 0, true, {0, f_.round(norm)}, norm, dual_arg);
    std::vector<interval> dU(static_cast<std::size_t>(nu));
    for (int i = 0; i < nu; ++i) {
      std::vector<rational> row(static_cast<std::size_t>(m));
      for (int j = 0; j < m; ++j) row[static_cast<std::size_t>(j)] = d_.EinvMt(i, j);
      const signed_sum s = over_lambda(row);
      // (E^-1 M' lambda)_k = (H z)_k - (H F)_k + (D lambda)_k, |(H z)_k| <= sqrt(H_kk) z
      std::vector<rational> defect(static_cast<std::size_t>(m));
      for (int j = 0; j < m; ++j)
        defect[static_cast<std::size_t>(j)] = abs_of(d_.EinvMt(i, j) - HMt_(i, j));
      const rational off = min_of(weighted(defect), over_lambda(defect).abs);
      const rational hz = sqrt_up(H_(i, i)) * z_;
      const interval& hf = hf_range_[static_cast<std::size_t>(i)];
      const interval sum{max_of(rational(-s.neg), rational(-hf.hi - hz - off)),
                         min_of(s.pos, rational(-hf.lo + hz + off))};
      const interval corr = summed(sum, m, s.abs);
      const rational corr_err = bin_ ? dot_error(m, s.abs) : e_;
      add("E^-1 M' lambda", i, false, corr, accumulated(m, s.abs), from_dual);
      const interval& xu = xu_range_[static_cast<std::size_t>(i)];
      // dU = x_unc - correction; exactly -H z plus the two roundings (binary: the two sums'
      // errors) and the data's defect
      interval du{xu.lo - corr.hi, xu.hi - corr.lo};
      const rational direct = hz + off + xu_[static_cast<std::size_t>(i)].err + corr_err +
                              xu_defect_[static_cast<std::size_t>(i)];
      du.lo = max_of(du.lo, rational(-direct));
      du.hi = min_of(du.hi, direct);
      dU[static_cast<std::size_t>(i)] = bin_ ? added(du) : on_grid(f_, du);
      add("dU", i, false, dU[static_cast<std::size_t>(i)], std::nullopt, from_dual);
    }
    for (int j = 0; j < p; ++j) {
      const interval& u = d_.u_prev[static_cast<std::size_t>(j)];
      add("u", j, false,
          added({u.lo + dU[static_cast<std::size_t>(j)].lo,
                 u.hi + dU[static_cast<std::size_t>(j)].hi}),
          std::nullopt, from_dual);
    }
  }

  void verdict() {
    out_.overflow_free = out_.dual.closes;
    for (const quantity_bound& b : out_.bounds) {
      std::string where =
          b.quantity + "[" + std::to_string(b.index + 1) + "]" +
          (b.every_sweep ? " (every sweep up to " + std::to_string(d_.max_sweeps) + ")" : "");
      if (!f_.holds(b.value.lo, b.value.hi) && bin_) {
        out_.overflow_free = false;
        out_.first_failure = where + " may reach " + std::to_string(to_double(b.value.max_abs())) +
                             ", beyond " + f_.name() + "'s largest finite value " +
                             std::to_string(to_double(f_.highest())) + ": may overflow";
        return;
      }
      if (!f_.holds(b.value.lo, b.value.hi)) {
        out_.overflow_free = false;
        out_.first_failure = where + " needs " +
                             std::to_string(f_.integer_bits_needed(b.value.lo, b.value.hi)) +
                             " integer bits; " + f_.name() + " has " +
                             std::to_string(f_.integer_bits) + ": may overflow";
        return;
      }
      if (b.accumulator && !f_.accumulator_holds(*b.accumulator)) {
        out_.overflow_free = false;
        out_.first_failure = "the accumulator of " + where + " may leave its " +
                             std::to_string(f_.accumulator_bits()) + " bits";
        return;
      }
    }
    if (!out_.dual.closes)
      out_.first_failure = "lambda: the dual bound does not close (" + out_.dual.reason + ")";
  }

  const step_data& d_;
  const qformat_exact& f_;
  rational e_;
  rational u_; ///< binary: the unit roundoff (0 in a Q format)
  bool bin_;   ///< binary floating point
  derivation out_;
  std::vector<interval> vars_;
  std::vector<affine> xu_, k_;
  std::vector<interval> xu_range_, k_range_;
  rmatrix H_, HMt_, T_;
  std::vector<interval> hf_range_, mhf_range_; ///< H F and M H F over the box, exact
  std::vector<rational> xu_defect_;            ///< max |x_unc~ - x_unc| before its rounding
  std::vector<rational> k_defect_, row_weight_, lambda_;
  std::vector<rational> row_all_;    ///< max_j |T~_ij| / gamma_lo_j
  std::vector<rational> row_abs_;    ///< sum_j |T~_ij|
  std::vector<rational> row_defect_; ///< max_j |T~_ij - T_ij| / gamma_lo_j
  rational zb_;                      ///< binary: the claimed z_bar (0: none)
  rational z_;                       ///< ||M' lambda + F||_H <= z_ at every iterate
  std::vector<rational> step_;       ///< |lambda_i^new - lambda_i^old| of one update
  rational phi_max_;
  struct psd_answer {
    rational t, beta;
    bool holds;
  };
  std::optional<psd_answer> psd_cache_;
  std::vector<int> class_rep_, class_of_, class_sign_; ///< reduce_rows()
  std::vector<rational> class_weight_;
  bool slater_ = false;
  std::string slater_reason_;
};

} // namespace

derivation derive(const step_data& d, const dual_choice& choice) { return deriver(d).run(choice); }

std::optional<std::int64_t> largest_budget(const step_data& d) {
  return largest_budget(d.format, d.m + d.n + 2 * d.q + d.p);
}

std::optional<std::int64_t> largest_budget(const qformat_exact& f, int updates) {
  if (!f.binary()) return std::nullopt;
  if (updates < 1) throw std::invalid_argument("largest_budget: updates must be positive");
  // the largest N with N updates u < 1/2
  const rational limit = rational(1, 2) / (rational(updates) * f.unit_roundoff());
  const integer most = ceil_of(limit) - 1;
  if (most > std::numeric_limits<std::int64_t>::max())
    return std::numeric_limits<std::int64_t>::max();
  return most.convert_to<std::int64_t>();
}

namespace {

// The lower fixed point of S = G(S) for one argument, found in doubles from phi / t, then
// proven exactly; a few margins, each proven or refused by the exact test.
// Binary floating point also needs z_bar: from the z of no rounding up, raised to the z each
// trial derives until the claim holds.
std::optional<dual_choice> lowest_closing(deriver& dv, const rational& split,
                                          const rational& beta) {
  const double t = split == 0 ? 1.0 : to_double(split);
  double s = to_double(dv.constants().phi_max) / t;
  const double r = (2 - t) / t;
  double z = dv.binary() ? std::sqrt(2 * r * r * to_double(dv.constants().phi_max)) * 1.01 : 0.0;
  const auto zr = [&](double v) { return v > 0 ? round_up(rational(v), 40) : rational(0); };
  for (int it = 0; it < 200; ++it) {
    if (!dv.closes_at({rational(s), split, beta, zr(z)})) {
      const dual_constants& c = dv.constants();
      if (dv.binary() && c.reason.rfind("z = ", 0) == 0) { // G closes; z_bar was too small
        z = std::max(to_double(c.z), z) * 1.01;
        continue;
      }
      const double quad = split == 0 ? to_double(c.t_defect) : to_double(beta);
      const double next = to_double(c.phi_max) / t + to_double(c.descent) +
                          to_double(c.k_defect) * s + quad * s * s / 2;
      if (!std::isfinite(next) || next > 1e300) return std::nullopt;
      s = std::max(next, s) * 1.0001 + 1e-12;
      continue;
    }
    for (const double margin : {1.0, 1.001, 1.01, 1.1}) {
      const dual_choice trial{round_up(rational(s * margin), 40), split, beta, zr(z)};
      if (dv.closes_at(trial)) return trial;
    }
    return std::nullopt;
  }
  return std::nullopt;
}

} // namespace

std::optional<dual_choice> propose_dual(const step_data& d) {
  deriver dv(d);
  dv.prepare();
  if (!dv.slater()) return std::nullopt;
  std::optional<dual_choice> best;
  const auto consider = [&](const rational& split, const rational& beta) {
    const std::optional<dual_choice> c = lowest_closing(dv, split, beta);
    if (c && (!best || c->s_bar < best->s_bar)) best = c;
  };
  consider(0, 0);
  for (const int k : {16, 15, 14, 12, 8, 4}) {
    // floating point: T~'s defect is relative 2^-p, so a split below 1, which costs phi (1/t -
    // 1), cannot pay for itself; only t = 1 (with beta) is tried beside the entrywise argument
    if (dv.binary() && k != 16) continue;
    const rational t(k, 16);
    const std::optional<rational> beta = dv.propose_beta(t);
    if (beta) consider(t, *beta);
  }
  return best;
}

} // namespace qmpc::proofs
