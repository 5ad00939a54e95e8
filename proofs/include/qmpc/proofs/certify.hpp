#pragma once
// qmpc certify: the range certificate of the scenario's controller step in a Q format (or in
// f32 or f64, every operation rounded to nearest) over
// the scenario's envelope, the worst values a sampled run observes next to each bound, and the
// smallest format of the word that is proven overflow-free. The certificate itself is checked
// by proofs/checker alone (certificate.hpp), which links none of this.

#include <qmpc/core/scenario.hpp>
#include <qmpc/core/unfit.hpp>
#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/proofs/certificate.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace qmpc::proofs {

/// What a certificate says of a format: overflow-free in the envelope (proven), a sampled input
/// of the envelope overflowed (refuted), the bounds do not close (not proven), or the step
/// cannot be run in the format at all (not certifiable).
enum class certificate_verdict { proven, refuted, not_proven, not_certifiable };
/// Every verdict, in that order.
inline constexpr certificate_verdict certificate_verdicts[] = {
    certificate_verdict::proven, certificate_verdict::refuted, certificate_verdict::not_proven,
    certificate_verdict::not_certifiable};
/// The words every output uses: "proven", "refuted", "not proven", "not certifiable".
constexpr const char* to_string(certificate_verdict v) {
  switch (v) {
  case certificate_verdict::proven: return "proven";
  case certificate_verdict::refuted: return "refuted";
  case certificate_verdict::not_proven: return "not proven";
  case certificate_verdict::not_certifiable: return "not certifiable";
  }
  return "?";
}
/// The verdict a word names (a report reads it back from its parts); nullopt for any other.
std::optional<certificate_verdict> parse_certificate_verdict(const std::string& word);

/// The certificate's description of a Q format (its integer/fraction split and policies).
qformat_exact exact_format(const qformat& f);
/// What a certificate can be written in, and why not the others (one sentence, for messages).
extern const char* const certifiable_scalars;
/// ... and of a scalar: a Q format, f32 or f64; nullopt for the others (f16, bf16, mp50).
std::optional<qformat_exact> exact_format(const scalar_spec& s);

/// The step's data in the format: the exact QP and the rounded data the controller really
/// runs (the core's own rounding), the envelope rounded outward. Throws setup_error (a value
/// of the offline data the format cannot hold, a remedy the certificate does not cover) or
/// scenario_error (no envelope).
step_data collect(const scenario& sc, const qformat& f);
/// The same for a scalar (a Q format, f32 or f64; setup_error "scalar" for the others).
step_data collect(const scenario& sc, const scalar_spec& s);

/// The worst value a run observed for one quantity class, next to its bound.
struct tightness {
  std::string quantity;
  double bound = 0;    ///< the largest |value| the certificate allows, over the class's entries
  double observed = 0; ///< the largest |value| observed
  [[nodiscard]] double ratio() const { return observed > 0 ? bound / observed : 0; }
};

/// One closed-loop step judged a posteriori on the exact QP.
struct posteriori_step {
  int k = 0;
  bool in_envelope = false;
  rational violation; ///< max_i (M dU - gamma)_i, 0 when feasible
  rational gap;       ///< J(dU) - d(lambda), exact
  /// ||dU - dU*||_2 <= distance_bound when dU is feasible (weak duality: sqrt(2 gap / mu))
  std::optional<rational> distance_bound;
  step_point point; ///< the inputs and what the step computed
};

/// The envelope's corners are sampled up to this many entries (2^d of them).
inline constexpr int max_corner_entries = 16;

struct certify_options {
  int samples = 256;       ///< interior points of the envelope, besides its corners
  bool corners = true;     ///< every corner of the envelope (2^d of them, d <= 16)
  std::uint64_t seed = 1;  ///< their draw
  std::optional<int> word; ///< also search the smallest format of this word (16, 32)
};

/// Why the step cannot be run in a format: a value of the offline data it cannot hold (the
/// core refuses to round it), or rounded data that are no step (a diagonal of the dual Hessian
/// rounded to zero or below: the step would divide by it).
struct unfit_step {
  std::string message; ///< the whole reason, one sentence
  /// the value that does not fit, when that is the reason (as qmpc check names it)
  std::optional<unfit_data> value;
};

struct certify_result {
  /// set when the step cannot be run in the format: it is then not certifiable, and data,
  /// bounds and evidence are empty (the word's splits are still searched)
  std::optional<unfit_step> unfit;
  std::string scenario; ///< the scenario's name
  qformat_exact format; ///< the format asked for
  step_data data;
  derivation bounds;
  std::vector<tightness> tight;
  std::size_t points = 0;    ///< step inputs sampled (corners, interior, closed loop)
  std::size_t outside = 0;   ///< observed values outside their bound (a bug if ever > 0)
  std::string first_outside; ///< the first of them
  /// an input in the envelope at which the sampled step overflowed (saturated or wrapped)
  std::optional<std::string> refutation;
  std::vector<posteriori_step> loop; ///< the scenario's closed loop, step by step
  rational mu;                       ///< a proven lower bound of E's smallest eigenvalue
  struct format_verdict {
    std::string name;
    bool proven = false;
    std::string why; ///< when not proven
  };
  std::vector<format_verdict> word;    ///< every split of the word, when asked
  std::optional<std::string> smallest; ///< the proven format with the fewest integer bits

  [[nodiscard]] certificate_verdict verdict() const {
    if (unfit) return certificate_verdict::not_certifiable;
    if (bounds.overflow_free) return certificate_verdict::proven;
    return refutation ? certificate_verdict::refuted : certificate_verdict::not_proven;
  }
  /// why not proven: why the step cannot be run, the refuting input, or the bounds' first
  /// failure (empty when proven)
  [[nodiscard]] std::string why() const {
    if (unfit) return unfit->message;
    return bounds.overflow_free ? std::string() : (refutation ? *refutation : bounds.first_failure);
  }
};

/// Throws scenario_error when the scenario has no envelope, and setup_error when it sets a
/// remedy the certificate does not cover or, in f32 or f64, a budget beyond largest_budget
/// (naming solver.max_sweeps). certify and collect call it first.
void require_certifiable(const scenario& sc, const qformat_exact& f);

/// The step inputs certify samples before its closed loop: the envelope's corners (2^d for its
/// d = 2n + q + p entries, when asked and d <= max_corner_entries) and the interior points.
std::uint64_t sampled_inputs(const scenario& sc, const certify_options& o);

certify_result certify(const scenario& sc, const qformat& f, const certify_options& o);
/// The same for a scalar: a Q format, f32 or f64 (the word's splits only for a Q format).
certify_result certify(const scenario& sc, const scalar_spec& s, const certify_options& o);

/// What reports show next to the measured ranges: the verdict, and by quantity class the
/// largest |value| the certificate allows and the worst a sampled run inside the envelope saw
/// (64 interior points and the closed loop's steps inside it). A step that cannot be run in the
/// format is the verdict "not certifiable" with no classes; throws what collect() throws for
/// the rest (no envelope, a remedy the certificate does not cover).
struct range_summary {
  certificate_verdict verdict = certificate_verdict::not_proven;
  std::string first_failure;
  std::vector<tightness> classes;
};
/// The options certified_ranges runs certify with: 64 interior points, no corners, no word.
certify_options range_summary_options();
range_summary certified_ranges(const scenario& sc, const qformat& f);
range_summary certified_ranges(const scenario& sc, const scalar_spec& s);

/// The certificate file: to_json(data, bounds) with the a-posteriori steps and the tightness.
/// Not for an unfit format (std::logic_error): there is no step to certify.
nlohmann::json certificate_json(const certify_result& r);
/// What certify --json prints: the certificate, or for a format the step cannot be run in the
/// scenario, the format, why ("unfit"), the verdict and the word's splits (no certificate:
/// "qmpc_certificate" is absent).
nlohmann::json certify_json(const certify_result& r);
/// The human summary.
std::string certify_text(const certify_result& r);

} // namespace qmpc::proofs
