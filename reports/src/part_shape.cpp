// The shape of a report part (qmpc report --shard), every field of it: what `qmpc merge`
// requires of each part before it combines them. The engine's JSON (verify/src/check_json.cpp)
// and the report's own sections (report_run.cpp) are what these shapes describe; a test checks
// that every part the program writes has them.

#include "part_shape.hpp"

#include <qmpc/proofs/certify.hpp>
#include <qmpc/verify/verdict.hpp>

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace qmpc::reports {
namespace {

using namespace jshape;

const std::int64_t int_max = std::numeric_limits<int>::max();

shape vec() { return array(number()); }
shape maybe_vec() { return nullable(vec()); }
shape matrix() { return array(vec()); }
shape strings() { return array(string()); }
shape maybe_number() { return nullable(number()); }
/// One of the words that to_string gives these values: the engine's own names of its enums.
template <class E, std::size_t N>
shape words_of(std::span<const E, N> values) {
  std::vector<std::string> words;
  for (const E v : values) words.emplace_back(to_string(v));
  return one_of(std::move(words));
}
shape verdict() { return words_of(std::span(verify::verdicts)); }
/// a rule's severity: a verdict other than pass
shape severity() { return words_of(std::span(verify::verdicts).subspan(1)); }
shape certificate_verdict_word() { return words_of(std::span(proofs::certificate_verdicts)); }

shape events() {
  return object({{"saturations", count()},
                 {"wraps", count()},
                 {"divisions_by_zero", count()},
                 {"invalid", count()},
                 {"checked_overflows", count()}});
}

shape kkt() {
  return object({{"stationarity", number()},
                 {"primal_violation", number()},
                 {"dual_violation", number()},
                 {"complementarity", number()}});
}

shape divergence() {
  return object({{"absolute", maybe_number()},
                 {"relative_to_range", maybe_number()},
                 {"bits", maybe_number()},
                 {"p99_relative_to_range", maybe_number()}});
}

shape percentiles() {
  return object({{"p50", number()}, {"p90", number()}, {"p99", number()}, {"max", number()}});
}

shape limit_violation() {
  return object({{"amount", number()},
                 {"fraction_of_limit", number()},
                 {"row", string()},
                 {"step", integer(-1, int_max)}});
}

shape step_metrics() {
  return object({{"k", count()},
                 {"status", one_of({"unconstrained_optimal", "converged", "budget_exhausted"})},
                 {"sweeps", count()},
                 {"last_dlambda2", number()},
                 {"dlambda2_per_sweep", vec()},
                 {"kkt", kkt()},
                 {"distance_to_optimum", number()},
                 {"move_error", number()},
                 {"objective_gap", number()},
                 {"du_violation", number()},
                 {"du_violation_fraction", number()},
                 {"u_violation", number()},
                 {"u_violation_fraction", number()},
                 {"reference_du_violation_fraction", number()},
                 {"reference_u_violation_fraction", number()},
                 {"divergence_dU", number()},
                 {"divergence_lambda", number()},
                 {"active_set_departure_sweep", integer(-1, int_max)},
                 {"active_rows", count()},
                 {"active_rows_optimum", count()},
                 {"degenerate_optimum", boolean()},
                 {"y", vec()},
                 {"u", vec()},
                 {"du", vec()},
                 {"fixed_events", events()}});
}

shape representation() {
  return object(
      {{"scalar", string()},
       {"format",
        object(
            {{"lowest", maybe_number()}, {"highest", maybe_number()}, {"resolution", number()}})},
       {"verdict", verdict()},
       {"reasons", strings()},
       {"findings",
        array(object({{"rule", string()}, {"severity", severity()}, {"message", string()}}))},
       {"warnings", strings()},
       {"unfit", nullable(object({{"matrix", string()},
                                  {"row", count()},
                                  {"col", count()},
                                  {"value", number()},
                                  {"format_lowest", number()},
                                  {"format_highest", number()},
                                  {"integer_bits_needed", integer(-1, 5000)},
                                  {"integer_bits_available", integer(-1, 63)},
                                  {"message", string()}}))},
       {"tolerance_in_type", number()},
       {"steps", count()},
       {"budget_hits", count()},
       {"budget_hit_rate", number()},
       {"sweeps", percentiles()},
       {"worst_kkt", kkt()},
       {"worst_distance_to_optimum", number()},
       {"worst_move_error", number()},
       {"worst_objective_gap", number()},
       {"worst_du_violation", limit_violation()},
       {"worst_u_violation", limit_violation()},
       {"worst_divergence_dU", number()},
       {"worst_divergence_lambda", number()},
       {"first_active_set_departure",
        object({{"sweep", integer(-1, int_max)}, {"step", integer(-1, int_max)}})},
       {"closed_loop_divergence_y", divergence()},
       {"closed_loop_divergence_u", divergence()},
       {"fixed_events", events()},
       {"non_finite", boolean()},
       {"ranges", array(object({{"quantity", string()},
                                {"min", maybe_number()},
                                {"max", maybe_number()},
                                {"count", count()},
                                {"non_finite", count()},
                                {"headroom_bits", maybe_number()},
                                {"fixed_events", events()},
                                {"source", one_of({"measured"})},
                                {"certified_max_abs", maybe_number()},
                                {"observed_in_envelope_max_abs", maybe_number()}}))},
       {"certificate",
        nullable(object({{"status", certificate_verdict_word()},
                         {"first_failure", string()},
                         {"classes", array(object({{"quantity", string()},
                                                   {"bound", number()},
                                                   {"observed_in_envelope", maybe_number()}}))}}))},
       {"per_step", array(step_metrics())}});
}

shape check_report(std::size_t representations) {
  return object(
      {{"qmpc_check", integer(1, 1)},
       {"scenario", string()},
       {"file", string()},
       {"steps", count()},
       {"max_sweeps", integer(1, int_max)},
       {"tolerance", number()},
       {"options", strings()},
       {"thresholds", object({{"fail_divergence_fraction_of_u_range", number()},
                              {"fail_extra_violation_fraction_of_limit", number()},
                              {"warn_divergence_fraction_of_u_range", number()},
                              {"warn_violation_fraction_of_limit", number()}})},
       {"rules", array(object({{"rule", string()}, {"severity", severity()}, {"text", string()}}))},
       {"rules_in_words", string()},
       {"reference", object({{"constrained_steps", count()},
                             {"degenerate_steps", count()},
                             {"infeasible_steps", count()},
                             {"kkt_certificate_worst", number()},
                             {"sweeps_needed", percentiles()},
                             {"sweeps_needed_capped", count()},
                             {"sweep_cap", integer(1, int_max)},
                             {"accuracy_fraction_of_smallest_rate_limit", number()},
                             {"y", matrix()},
                             {"u", matrix()}})},
       {"representations", array(representation(), representations)}});
}

shape box() { return object({{"min", vec()}, {"max", vec()}}); }

shape problem() {
  return object(
      {{"model", object({{"states", integer(1, int_max)},
                         {"inputs", integer(1, int_max)},
                         {"outputs", integer(1, int_max)},
                         {"A", matrix()},
                         {"B", matrix()},
                         {"C", matrix()},
                         {"given_in_continuous_time", boolean()},
                         {"sample_time", number()}})},
       {"horizon", object({{"prediction", integer(1, int_max)}, {"control", integer(1, int_max)}})},
       {"weights", object({{"input_rate", vec()}, {"output", maybe_vec()}})},
       {"constraints", object({{"u_min", maybe_vec()},
                               {"u_max", maybe_vec()},
                               {"du_min", maybe_vec()},
                               {"du_max", maybe_vec()},
                               {"y_min", maybe_vec()},
                               {"y_max", maybe_vec()}})},
       {"solver", object({{"max_sweeps", integer(1, int_max)},
                          {"tolerance", number()},
                          {"dual_update", one_of({"incremental", "full"})},
                          {"relaxation", number()},
                          {"stop", one_of({"dlambda", "kkt"})},
                          {"kkt_tolerance", number()},
                          {"two_sided", boolean()},
                          {"polish_rounds", integer(0, 100)}})},
       {"options", object({{"warm_start", boolean()},
                           {"project_applied_move", boolean()},
                           {"shift_warm_start", boolean()}})},
       {"options_in_force", strings()},
       {"initial",
        object({{"x", vec()}, {"xm", maybe_vec()}, {"xm_prev", maybe_vec()}, {"u_prev", vec()}})},
       {"reference", vec()},
       {"steps", integer(1, int_max)},
       {"plant_differs_from_model", boolean()},
       {"envelope", nullable(object({{"state", box()},
                                     {"state_increment", box()},
                                     {"reference", box()},
                                     {"u_prev", box()}}))}});
}

shape sweep_row() {
  const shape maybe_divergence = object({{"absolute", maybe_number()},
                                         {"relative_to_range", maybe_number()},
                                         {"bits", maybe_number()},
                                         {"p99_relative_to_range", maybe_number()}});
  return object({{"scalar", string()},
                 {"word_bits", integer(1, 64)},
                 {"integer_bits", integer(0, 63)},
                 {"fraction_bits", integer(0, 63)},
                 {"verdict", verdict()},
                 {"fits", boolean()},
                 {"reason", nullable(string())},
                 {"closed_loop_divergence_u", maybe_divergence},
                 {"closed_loop_divergence_y", maybe_divergence},
                 {"worst_divergence_dU", maybe_number()},
                 {"worst_du_violation_fraction", maybe_number()},
                 {"worst_u_violation_fraction", maybe_number()},
                 {"worst_primal_violation", maybe_number()},
                 {"budget_hits", nullable(count())},
                 {"steps", nullable(count())},
                 {"fixed_events", nullable(count())},
                 {"least_headroom_bits", maybe_number()}});
}

shape sample(std::size_t representations) {
  return object(
      {{"index", count()},
       {"xm", maybe_vec()},
       {"xm_prev", maybe_vec()},
       {"reference", vec()},
       {"u_prev", vec()},
       {"reference_loop", object({{"constrained_steps", count()},
                                  {"sweeps_needed_max", number()},
                                  {"sweeps_needed_p90", number()}})},
       {"representations", array(object({{"scalar", string()},
                                         {"verdict", verdict()},
                                         {"worst_du_violation_fraction", maybe_number()},
                                         {"worst_u_violation_fraction", maybe_number()},
                                         {"closed_loop_divergence_u_relative", maybe_number()},
                                         {"closed_loop_divergence_u_bits", maybe_number()},
                                         {"closed_loop_divergence_y_relative", maybe_number()},
                                         {"worst_primal_violation", maybe_number()},
                                         {"budget_hits", count()},
                                         {"steps", count()},
                                         {"sweeps_max", maybe_number()},
                                         {"fixed_events", count()},
                                         {"reasons", strings()}}),
                                 representations)}});
}

} // namespace

void check_part_shape(const json& part) {
  // the header first: what the rest of the shape depends on
  const shape settings = object({{"scalars", strings()},
                                 {"steps", integer(-1, int_max)},
                                 {"monte_carlo_samples", integer(0, 10000000)},
                                 {"seed", count()},
                                 {"precision_sweep", strings()},
                                 {"sweep_cap", integer(1, int_max)},
                                 {"accuracy_fraction_of_smallest_rate_limit", number()}});
  const shape header = object({{"index", integer(1, 100000)}, {"count", integer(1, 100000)}});
  object_with({{"schema", one_of({"qmpc-report-part"})},
               {"schema_version", integer(report_schema_version, report_schema_version)},
               {"part", header},
               {"settings", settings}})
      .check(part, "");
  const std::size_t reps = part.at("settings").at("scalars").size();
  const std::size_t sweep = part.at("settings").at("precision_sweep").size();
  const bool first = part.at("part").at("index").get<int>() == 1;
  const shape scenario =
      first
          ? object({{"file", string()},
                    {"fingerprint", string()},
                    {"name", string()},
                    {"description", string()},
                    {"warnings", strings()},
                    {"problem", problem()},
                    {"nominal", check_report(reps)},
                    {"precision_sweep", array(sweep_row(), sweep)},
                    {"samples", array(sample(reps))}})
          : object(
                {{"file", string()}, {"fingerprint", string()}, {"samples", array(sample(reps))}});
  object({{"schema", string()},
          {"schema_version", count()},
          {"part", header},
          {"settings", settings},
          {"scenarios", array(scenario)}})
      .check(part, "");
}

} // namespace qmpc::reports
