#pragma once
// A range certificate of one controller step in a Q format, and the independent checker.
//
// The certificate states the step exactly: the exact QP (the 50-digit reference's values, each
// an exact binary fraction), the rounded offline data the step really runs (raw integers), the
// envelope of the step's inputs, and the budget. derive() bounds every stored quantity of the
// step over the envelope in the format's own arithmetic (each operation an exact integer
// operation and one known rounding), and check() re-derives every bound from the file and
// compares it with what the file states. Both use only this folder's exact arithmetic: the
// checker links neither the controller's code nor the verification engine.
//
// The arguments (see the comments in derive.cpp for the derivations):
//  - input box: the envelope's values rounded outward into the format;
//  - affine range: a sum of products of data and inputs, exact over the box, plus the
//    rounding of each earlier result (rounding is monotone, so the rounded range is exact);
//  - dual bound: the weighted sum S = gamma' lambda of every iterate of every sweep is at most
//    S_bar, from weak duality at the Slater point dU = 0 and the descent of the dual along each
//    coordinate, extended to the rounded data and to the rounding of every update; the rounded
//    dual Hessian's defect is bounded entrywise or, where that is too coarse, by a matrix that
//    is proven positive definite exactly (dual_choice);
//  - from the dual bound: sums over lambda bounded by S_bar and the row's data.

#include <qmpc/proofs/exact.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace qmpc::proofs {

/// The step a certificate is about.
struct step_data {
  std::string scenario; ///< its name, for messages
  qformat_exact format;
  int n = 0, q = 0, p = 0, nu = 0, m = 0; ///< plant states, outputs, inputs, moves, rows
  int max_sweeps = 40;
  /// how the step gets T(i,:) lambda: kept up to date by each change (incremental) or summed
  /// afresh for each row (full); the same bits in a Q format, not in floating point
  bool incremental = true;
  // the exact QP: E nu x nu, F = Fx x + Fr r, rows M dU <= gamma = g0 + Gu u(k-1) + Gx x; C q x n
  rmatrix C, E, Fx, Fr, M, g0, Gu, Gx;
  // the rounded data the step runs, values of the format (the file holds their raw integers)
  rmatrix Cm, Kx, Kr, Mr, g0r, Gur, Gxr, Tdual, neg_diag, inv_diag, EinvMt;
  // the step's inputs, values of the format: xm(k), xm(k) - xm(k-1), r(k), u(k-1)
  std::vector<interval> xm, dx, r, u_prev;
};

/// The range of one stored quantity.
struct quantity_bound {
  std::string quantity;     ///< "x", "x_unc", "gamma", ..., as the report names them
  int index = 0;            ///< entry, from 0
  bool every_sweep = false; ///< holds after every update of every sweep up to the budget
  interval value;           ///< the stored value lies in [lo, hi]
  /// the largest |partial sum| of the sum of products that produced it (its accumulator)
  std::optional<rational> accumulator;
  std::string argument; ///< which argument bounds it
};

/// The constants of the dual bound.
struct dual_constants {
  std::vector<rational> gamma_lo, gamma_hi; ///< each row's exact gamma over the envelope
  rational phi_max;                         ///< max over the envelope of 1/2 F' E^-1 F
  rational k_defect;                        ///< a = max_i |K~_i - K_i| / gamma_lo_i
  rational t_defect;                        ///< b = max_ij |T~_ij - T_ij| / (gamma_lo_i gamma_lo_j)
  rational descent; ///< Q: how far the rounded updates can raise the dual over the budget
  rational s_bar;   ///< the claimed bound on gamma' lambda
  rational split;   ///< t of the semidefinite argument (0: the entrywise argument)
  rational beta;    ///< its beta
  rational z;       ///< ||M' lambda + F||_H <= z at every iterate (from the dual bound)
  rational z_bar;   ///< binary floating point: the claim z <= z_bar the rounding rests on
  bool closes = false;
  std::string reason; ///< why it does not close
};

struct derivation {
  std::vector<quantity_bound> bounds;
  dual_constants dual;
  bool overflow_free = false;
  std::string first_failure; ///< the first quantity, in the step's order, that may overflow
};

/// The dual bound's claim and how it bounds lambda' D lambda, D = T~ - T the defect of the
/// rounded dual Hessian (S = gamma' lambda):
///  - entrywise (split = 0): |lambda' D lambda| <= b S^2 with b = t_defect;
///  - semidefinite (0 < split = t <= 1): T~ - t T + beta W^2 is positive definite, proven
///    exactly, on the classes of rows of M that are equal or opposite (where T~ keeps that
///    relation; otherwise row by row), W the smallest gamma_lo of each class; so lambda' D lambda
///    >= -(1 - t) lambda' T lambda - beta S^2 for lambda >= 0. It keeps the part of 1/2 ||M' lambda
///    + F||_H^2 that the entrywise argument drops, which is what the defect on the rows of small
///    slack needs.
/// Binary floating point also claims z_bar >= ||M' lambda + F||_H at every iterate (0: no
/// claim): it bounds each row sum |(T~ lambda)_i| by sqrt(T_ii) z_bar + |(M H F)_i| + the
/// defect's share, far below S_bar max_j |T~_ij| / gamma_lo_j, and so the rounding of the sums;
/// the bound closes only when the z it derives is at most z_bar.
struct dual_choice {
  rational s_bar;
  rational split = 0;
  rational beta = 0;
  rational z_bar = 0;
};

/// The bounds of every stored quantity of the step over its envelope, with the dual bound as
/// chosen. Throws std::invalid_argument when the data are not a step (shapes, T~ not symmetric
/// or a diagonal entry not positive).
derivation derive(const step_data& d, const dual_choice& choice);
/// The largest sweep budget the rounding bounds hold for in a binary format: below it the
/// budget's updates, max_sweeps (m + n + 2q + p), times the unit roundoff stay under 1/2 (f32
/// on the quadcopter scenario, m + n + 2q + p = 48: 174762 sweeps). None for a Q format, whose
/// bounds hold for any budget. derive() refuses data with a larger budget.
std::optional<std::int64_t> largest_budget(const step_data& d);
/// The same for a format and m + n + 2q + p `updates` a sweep (std::invalid_argument below 1).
std::optional<std::int64_t> largest_budget(const qformat_exact& f, int updates);
/// A choice at which the dual bound closes, found numerically (derive proves it): the one with
/// the smallest S_bar; nullopt when none is found (no Slater point 0 in the envelope, or
/// rounding too coarse).
std::optional<dual_choice> propose_dual(const step_data& d);

/// One computed step at given inputs, for the a-posteriori distance to the optimum.
struct step_point {
  std::vector<rational> x, r, u_prev; ///< the inputs (x = [xm(k) - xm(k-1); Cm xm(k)])
  std::vector<rational> dU, lambda;   ///< what the step computed
};

/// The a-posteriori judgement of a step on the exact QP at its inputs: the largest row
/// violation of dU (0 when feasible) and the duality gap J(dU) - d(lambda). For a feasible dU,
/// 1/2 ||dU - dU*||_E^2 <= J(dU) - J* <= gap (weak duality), so ||dU - dU*||_2 <=
/// sqrt(2 gap / mu) for any mu <= the smallest eigenvalue of E.
struct posteriori {
  rational violation, gap;
};
posteriori evaluate(const step_data& d, const rmatrix& H, const step_point& s);
/// Whether E - mu I is positive definite (mu a proven lower bound of E's eigenvalues).
bool eigen_lower_bound(const rmatrix& E, const rational& mu);

/// A value of the format as the file's raw integer (Q format: raw; binary: its bit pattern).
nlohmann::json raw_json(const qformat_exact& f, const rational& x);
/// The value of a file's raw integer; throws certificate_error naming `where`.
rational raw_value(const qformat_exact& f, const nlohmann::json& v, const std::string& where);

/// The certificate as a file.
nlohmann::json to_json(const step_data& d, const derivation& r);
/// A certificate's "format": the name, the split or precision, rounding, overflow and storage.
nlohmann::json format_json(const qformat_exact& f);
/// The step a certificate states; throws certificate_error naming the field.
step_data step_from_json(const nlohmann::json& j);

class certificate_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// The checker's verdict on a certificate file.
struct check_outcome {
  bool pass = false;
  std::vector<std::string> failures; ///< each names what broke
  bool overflow_free = false;        ///< the re-derived verdict
  std::string summary;               ///< one line
};

/// Re-derives every bound of the certificate from its data and compares: the rounded data must
/// be the exact data rounded into the format, every stated bound must contain the re-derived
/// one, the stated S_bar must close, the verdict must follow, and each a-posteriori step must
/// recompute to what it states.
check_outcome check(const nlohmann::json& certificate);

} // namespace qmpc::proofs
