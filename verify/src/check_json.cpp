// The engine's results as JSON, every number; the gate and the reports read them.

#include <qmpc/verify/check.hpp>

#include <cmath>

namespace qmpc::verify {

using json = nlohmann::json;

json to_json(const divergence& d) {
  return {{"absolute", finite_or_null(d.absolute)},
          {"relative_to_range", finite_or_null(d.relative)},
          {"bits", finite_or_null(d.bits)},
          {"p99_relative_to_range", finite_or_null(d.p99_relative)}};
}
json to_json(const fixed_event_counts& e) {
  return {{"saturations", e.saturations},
          {"wraps", e.wraps},
          {"divisions_by_zero", e.divisions_by_zero},
          {"invalid", e.invalid},
          {"checked_overflows", e.checked_overflows}};
}
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json to_json(const std::optional<unfit_data>& u) {
  if (!u) return nullptr;
  return unfit_json<json>(*u);
}
namespace {

using verify::to_json;

json to_json(const percentiles& p) {
  return {{"p50", p.p50}, {"p90", p.p90}, {"p99", p.p99}, {"max", p.max}};
}
json to_json(const kkt_residuals<double>& k) {
  return {{"stationarity", k.stationarity},
          {"primal_violation", k.primal_violation},
          {"dual_violation", k.dual_violation},
          {"complementarity", k.complementarity}};
}
json to_json(const limit_violation& v) {
  return {
      {"amount", v.amount}, {"fraction_of_limit", v.fraction}, {"row", v.row}, {"step", v.step}};
}
json to_json(const step_metrics& m) {
  return {{"k", m.k},
          {"status", to_string(m.status)},
          {"sweeps", m.sweeps},
          {"last_dlambda2", m.last_dlambda2},
          {"dlambda2_per_sweep", m.dlambda2},
          {"kkt", to_json(m.kkt)},
          {"distance_to_optimum", m.distance_to_optimum},
          {"move_error", m.move_error},
          {"objective_gap", m.objective_gap},
          {"du_violation", m.du_violation},
          {"du_violation_fraction", m.du_violation_fraction},
          {"u_violation", m.u_violation},
          {"u_violation_fraction", m.u_violation_fraction},
          {"reference_du_violation_fraction", m.reference_du_violation_fraction},
          {"reference_u_violation_fraction", m.reference_u_violation_fraction},
          {"divergence_dU", m.divergence_dU},
          {"divergence_lambda", m.divergence_lambda},
          {"active_set_departure_sweep", m.active_set_departure},
          {"active_rows", m.active_rows},
          {"active_rows_optimum", m.active_rows_optimum},
          {"degenerate_optimum", m.degenerate_optimum},
          {"y", m.y},
          {"u", m.u},
          {"du", m.du},
          {"fixed_events", to_json(m.events)}};
}
json to_json(const representation_check& c) {
  json ranges = json::array();
  for (const range_entry& e : c.ranges)
    ranges.push_back({{"quantity", e.range.name},
                      {"min", finite_or_null(e.range.min)},
                      {"max", finite_or_null(e.range.max)},
                      {"count", e.range.count},
                      {"non_finite", e.range.non_finite},
                      {"headroom_bits", finite_or_null(e.headroom_bits)},
                      {"fixed_events", to_json(e.range.events)},
                      {"source", "measured"}});
  json steps = json::array();
  for (const step_metrics& m : c.per_step) steps.push_back(to_json(m));
  json reasons = json::array();
  json findings = json::array();
  for (const finding& f : c.findings) {
    reasons.push_back(f.message);
    findings.push_back({{"rule", to_string(f.id)},
                        {"severity", to_string(f.severity_of())},
                        {"message", f.message}});
  }
  return {{"scalar", c.scalar},
          {"format",
           {{"lowest", finite_or_null(c.format_lowest)},
            {"highest", finite_or_null(c.format_highest)},
            {"resolution", c.format_resolution}}},
          {"verdict", to_string(c.result)},
          {"reasons", reasons},
          {"findings", findings},
          {"warnings", c.warnings},
          {"unfit", to_json(c.unfit)},
          {"tolerance_in_type", c.tolerance_in_type},
          {"steps", c.steps},
          {"budget_hits", c.budget_hits},
          {"budget_hit_rate", c.steps > 0 ? static_cast<double>(c.budget_hits) / c.steps : 0.0},
          {"sweeps", to_json(c.sweeps)},
          {"worst_kkt", to_json(c.worst_kkt)},
          {"worst_distance_to_optimum", c.worst_distance_to_optimum},
          {"worst_move_error", c.worst_move_error},
          {"worst_objective_gap", c.worst_objective_gap},
          {"worst_du_violation", to_json(c.worst_du)},
          {"worst_u_violation", to_json(c.worst_u)},
          {"worst_divergence_dU", c.worst_divergence_dU},
          {"worst_divergence_lambda", c.worst_divergence_lambda},
          {"first_active_set_departure",
           {{"sweep", c.first_active_set_departure}, {"step", c.first_departure_step}}},
          {"closed_loop_divergence_y", to_json(c.loop_y)},
          {"closed_loop_divergence_u", to_json(c.loop_u)},
          {"fixed_events", to_json(c.events)},
          {"non_finite", c.non_finite},
          {"ranges", ranges},
          {"per_step", steps}};
}

json rules_json(const verdict_thresholds& t) {
  json out = json::array();
  for (const rule r : all_rules)
    out.push_back(
        {{"rule", to_string(r)}, {"severity", to_string(severity(r))}, {"text", describe(r, t)}});
  return out;
}

} // namespace

json to_json(const check_report& r) {
  json reps = json::array();
  for (const representation_check& c : r.representations) reps.push_back(to_json(c));
  return {{"qmpc_check", 1},
          {"scenario", r.name},
          {"file", r.file},
          {"steps", r.steps},
          {"max_sweeps", r.max_sweeps},
          {"tolerance", r.tolerance},
          {"options", r.options},
          {"thresholds",
           {{"fail_divergence_fraction_of_u_range", r.thresholds.fail_divergence},
            {"fail_extra_violation_fraction_of_limit", r.thresholds.fail_extra_violation},
            {"warn_divergence_fraction_of_u_range", r.thresholds.warn_divergence},
            {"warn_violation_fraction_of_limit", r.thresholds.warn_violation}}},
          {"rules", rules_json(r.thresholds)},
          {"rules_in_words", describe_verdicts(r.thresholds)},
          {"reference",
           {{"constrained_steps", r.constrained_steps},
            {"degenerate_steps", r.degenerate_steps},
            {"infeasible_steps", r.infeasible_steps},
            {"kkt_certificate_worst", r.reference_kkt_worst},
            {"sweeps_needed", to_json(r.sweeps_needed)},
            {"sweeps_needed_capped", r.sweeps_needed_capped},
            {"sweep_cap", r.settings.sweep_cap},
            {"accuracy_fraction_of_smallest_rate_limit", r.settings.accuracy},
            {"y", r.reference_y},
            {"u", r.reference_u}}},
          {"representations", reps}};
}

} // namespace qmpc::verify
