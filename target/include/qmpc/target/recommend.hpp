#pragma once
// Float or fixed point for this target: every candidate representation judged by the
// verification engine over the scenario's closed loop, at the scenario's sweep budget and at the
// smallest budget that brings the applied move within the stated accuracy, cold and warm
// started; the cost of each that meets the accuracy measured on the target (measure.hpp); then
// a ranked table and a recommendation in words.

#include <qmpc/target/measure.hpp>
#include <qmpc/verify/verdict.hpp>
#include <qmpc/verify/work.hpp>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace qmpc::target {

struct recommend_settings {
  std::string target = "cortex-m4f";
  std::optional<double> clock_mhz; ///< default: the target's typical_clock_mhz
  double rate_hz = 250;            ///< the control rate
  double accuracy = 0.01;          ///< applied move within this fraction of the smallest rate limit
  int monte_carlo = 8;             ///< with an envelope: samples each candidate is judged on too
  std::uint64_t seed = 1;          ///< their seed
  int threads = 1;
  /// candidates in a Q format, f32 or f64 fit only when qmpc certify proves their step
  /// overflow-free over the scenario's envelope (f16 and bf16 have no certificate and are not
  /// held to it)
  bool require_proven = false;
};

struct candidate {
  std::string scalar;
  int max_sweeps = 40;
  bool warm_start = false;
  bool scenario_budget = true; ///< the scenario's budget (else the one accuracy needs)
  // accuracy and safety, from the engine over the closed loop
  verify::verdict result = verify::verdict::pass;
  double worst_move_error = 0; ///< fraction of the smallest rate limit
  /// The same over the Monte-Carlo samples' closed loops (-1: none run).
  double mc_worst_move_error = -1;
  int budget_hits = 0, steps = 0;
  double worst_du_violation = 0, worst_u_violation = 0; ///< fractions of the limits
  std::uint64_t fixed_events = 0;
  std::string unfit; ///< why the format cannot hold the data, if so
  bool accurate = false;
  /// with require_proven, Q formats: "proven", or why not (the certificate's first failure)
  std::string certificate;
  // cost, measured on the target (when accurate)
  std::optional<measurement> cost;
  std::uint64_t instructions = 0; ///< the most over the measured steps
  double modelled_cycles = 0;     ///< likewise (a model)
  double step_us = 0;             ///< modelled cycles at the clock
  double period_share = 0;        ///< step_us / sample period
  bool fits = false;              ///< accurate, bit-identical on the target and within the period
  std::string verdict_in_words;
};

struct recommendation {
  std::string scenario, target;
  double clock_mhz = 0, rate_hz = 0, accuracy = 0;
  bool require_proven = false; ///< Q formats fit only when proven overflow-free
  int monte_carlo = 0;         ///< samples drawn from the envelope (0: none, or no envelope)
  std::uint64_t seed = 1;
  int scenario_budget = 40;
  int needed_budget = 40; ///< the smallest that meets the accuracy in reference precision
  std::vector<candidate> candidates; ///< ranked: fitting ones first, cheapest first
  std::string summary;               ///< the recommendation and its reasons, in words
  std::string compiler, qemu;
  double seconds = 0;
};

/// The candidates: f64, f32 and the Q formats of 16- and 32-bit words (every split), screened
/// at the scenario's budget; the two most accurate of each word go on. Throws toolchain_error
/// without the cross compiler or QEMU.
recommendation recommend(const scenario& sc, const recommend_settings& settings);

/// The bound of recommend (verify/work.hpp): the screen of every representation at the
/// scenario's budget with the sweep cap, then the shortlist (at most two formats of each word
/// after f64 and f32) cold and warm, on the scenario and its Monte-Carlo samples, at each budget
/// it may try (the scenario's, the one exact arithmetic needs, twice and four times that: the
/// need is at most the larger of the scenario's budget and the sweep cap), each candidate's
/// closed loop recorded for its target cases, and its certified ranges when a proof is required.
/// It leaves out the QEMU runs, which count one step's instructions on the target.
verify::work_estimate estimate_recommend(const scenario& sc, const recommend_settings& settings);

/// What recommend --require-proven holds a candidate to: "proven" when qmpc certify proves the
/// cold-started step of this Q format overflow-free over the scenario's envelope, else why not
/// ("refuted: ...", "not proven: ...", a warm start, no envelope); empty for floating point.
std::string overflow_certificate(const scenario& sc, const std::string& scalar, bool warm_start);

std::string to_text(const recommendation& r);
nlohmann::json to_json(const recommendation& r);

} // namespace qmpc::target
