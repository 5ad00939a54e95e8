// The forms of a check report: JSON with every number, and text for people.

#include <qmpc/reports/check.hpp>

#include <fmt/format.h>

#include <cmath>

namespace qmpc::reports {
namespace {

using json = nlohmann::json;

json to_json(const percentiles& p) {
  return {{"p50", p.p50}, {"p90", p.p90}, {"p99", p.p99}, {"max", p.max}};
}
json to_json(const kkt_residuals<double>& k) {
  return {{"stationarity", k.stationarity},
          {"primal_violation", k.primal_violation},
          {"dual_violation", k.dual_violation},
          {"complementarity", k.complementarity}};
}
json to_json(const fixed_event_counts& e) {
  return {{"saturations", e.saturations},
          {"wraps", e.wraps},
          {"divisions_by_zero", e.divisions_by_zero},
          {"invalid", e.invalid},
          {"checked_overflows", e.checked_overflows}};
}
json to_json(const limit_violation& v) {
  return {
      {"amount", v.amount}, {"fraction_of_limit", v.fraction}, {"row", v.row}, {"step", v.step}};
}
json to_json(const step_metrics& m) {
  return {{"k", m.k},
          {"status", m.status},
          {"sweeps", m.sweeps},
          {"last_dlambda2", m.last_dlambda2},
          {"dlambda2_per_sweep", m.dlambda2},
          {"kkt", to_json(m.kkt)},
          {"distance_to_optimum", m.distance_to_optimum},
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

} // namespace

json to_json(const divergence& d) {
  return {{"absolute", d.absolute}, {"relative_to_range", d.relative}, {"bits", d.bits}};
}
/// JSON has no infinity: an unbounded headroom is written as null.
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json to_json(const check_report& r) {
  json reps = json::array();
  for (const representation_check& c : r.representations) {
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
    reps.push_back(
        {{"scalar", c.scalar},
         {"format",
          {{"lowest", finite_or_null(c.format_lowest)},
           {"highest", finite_or_null(c.format_highest)},
           {"resolution", c.format_resolution}}},
         {"verdict", c.verdict},
         {"reasons", c.reasons},
         {"warnings", c.warnings},
         {"tolerance_in_type", c.tolerance_in_type},
         {"steps", c.steps},
         {"budget_hits", c.budget_hits},
         {"budget_hit_rate", c.steps > 0 ? static_cast<double>(c.budget_hits) / c.steps : 0.0},
         {"sweeps", to_json(c.sweeps)},
         {"worst_kkt", to_json(c.worst_kkt)},
         {"worst_distance_to_optimum", c.worst_distance_to_optimum},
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
         {"per_step", steps}});
  }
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
          {"reference",
           {{"constrained_steps", r.constrained_steps},
            {"degenerate_steps", r.degenerate_steps},
            {"kkt_certificate_worst", r.reference_kkt_worst},
            {"sweeps_needed", to_json(r.sweeps_needed)},
            {"sweeps_needed_capped", r.sweeps_needed_capped},
            {"sweep_cap", r.settings.sweep_cap},
            {"accuracy_fraction_of_smallest_rate_limit", r.settings.accuracy},
            {"y", r.reference_y},
            {"u", r.reference_u}}},
          {"representations", reps}};
}

std::string to_text(const check_report& r) {
  std::string out = fmt::format("{} ({})\n", r.name, r.file);
  out += r.steps == 0 ? std::string("the single QP at the scenario's state")
                      : fmt::format("closed loop, {} steps", r.steps);
  out += fmt::format("; Hildreth with {} sweeps, tolerance {:g}\n", r.max_sweeps, r.tolerance);
  for (const auto& o : r.options) out += "option in force: " + o + "\n";
  out += fmt::format(
      "reference (50 digits, exact optimum by active set, certified by KKT residuals <= {:.1e}): "
      "{} of {} steps constrained{}; to bring "
      "the applied move within {:g}% of the smallest rate limit Hildreth needs {:.0f} sweeps "
      "(median), {:.0f} (90th percentile), {:.0f} (worst){}\n",
      r.reference_kkt_worst, r.constrained_steps, r.reference_y.size(),
      r.degenerate_steps > 0 ? fmt::format(" ({} degenerate)", r.degenerate_steps) : "",
      100 * r.settings.accuracy, r.sweeps_needed.p50, r.sweeps_needed.p90, r.sweeps_needed.max,
      r.sweeps_needed_capped > 0 ? fmt::format("; {} steps did not get there within the cap of {}",
                                               r.sweeps_needed_capped, r.settings.sweep_cap)
                                 : "");
  out += fmt::format("verdicts: fail above {:g}% divergence of applied u from the reference loop "
                     "(of the u range), on wraps or non-finite values, or on {:g}% more limit "
                     "violation than the reference; warn on budget hits, violations above {:g}% "
                     "of a limit, saturations, or {:g}% divergence\n",
                     100 * r.thresholds.fail_divergence, 100 * r.thresholds.fail_extra_violation,
                     100 * r.thresholds.warn_violation, 100 * r.thresholds.warn_divergence);
  for (const representation_check& c : r.representations) {
    out += fmt::format("\n{}: {}", c.scalar,
                       c.verdict == "pass" ? "PASS" : (c.verdict == "warn" ? "WARN" : "FAIL"));
    if (!c.reasons.empty()) out += " - " + c.reasons.front();
    out += "\n";
    for (std::size_t i = 1; i < c.reasons.size(); ++i) out += "  also: " + c.reasons[i] + "\n";
    out += fmt::format("  KKT on the exact QP (worst step): stationarity {:.3g}, primal {:.3g}, "
                       "dual {:.3g}, complementarity {:.3g}; distance to the optimum {:.3g}\n",
                       c.worst_kkt.stationarity, c.worst_kkt.primal_violation,
                       c.worst_kkt.dual_violation, c.worst_kkt.complementarity,
                       c.worst_distance_to_optimum);
    out += "  applied moves: ";
    out +=
        c.worst_du.amount > 0
            ? fmt::format("worst rate violation {:.3g} ({}, {:.2f}x the limit, step {})",
                          c.worst_du.amount, c.worst_du.row, c.worst_du.fraction, c.worst_du.step)
            : std::string("within the rate limits");
    out += c.worst_u.amount > 0
               ? fmt::format("; worst input violation {:.3g} ({}, {:.2f}x, step {})",
                             c.worst_u.amount, c.worst_u.row, c.worst_u.fraction, c.worst_u.step)
               : std::string("; within the input limits");
    out += "\n";
    out +=
        fmt::format("  convergence: budget hit on {} of {} steps ({:.1f}%); sweeps median {:.0f}, "
                    "90th percentile {:.0f}, max {:.0f}\n",
                    c.budget_hits, c.steps, c.steps ? 100.0 * c.budget_hits / c.steps : 0.0,
                    c.sweeps.p50, c.sweeps.p90, c.sweeps.max);
    out += fmt::format("  divergence from the reference: per step dU {:.3g}, lambda {:.3g}; closed "
                       "loop u {:.3g} ({:.1f} bits of the u range), y {:.3g} ({:.1f} bits)",
                       c.worst_divergence_dU, c.worst_divergence_lambda, c.loop_u.absolute,
                       c.loop_u.bits, c.loop_y.absolute, c.loop_y.bits);
    out += c.first_active_set_departure > 0
               ? fmt::format("; active set departs at sweep {} of step {}\n",
                             c.first_active_set_departure, c.first_departure_step)
               : std::string("; active set never departs\n");
    out += fmt::format("  fixed-point events: {} saturations, {} wraps, {} divisions by zero, {} "
                       "invalid\n",
                       c.events.saturations, c.events.wraps, c.events.divisions_by_zero,
                       c.events.invalid);
    double tight = std::numeric_limits<double>::infinity();
    std::string tight_name;
    for (const range_entry& e : c.ranges)
      if (e.headroom_bits < tight) {
        tight = e.headroom_bits;
        tight_name = e.range.name;
      }
    if (std::isfinite(tight))
      out += fmt::format("  ranges (measured): least headroom {:.1f} bits, in {}\n", tight,
                         tight_name);
    for (const auto& w : c.warnings) out += "  warning: " + w + "\n";
  }
  return out;
}

} // namespace qmpc::reports
