// The rules behind a verdict: each with its severity, its description (with the threshold) and
// the test that fires it, side by side.

#include <qmpc/verify/check.hpp>
#include <qmpc/verify/verdict.hpp>

#include <fmt/format.h>

#include <optional>

namespace qmpc::verify {
namespace {

struct context {
  const representation_check& r;
  int max_sweeps;
  const verdict_thresholds& t;
};

struct rule_definition {
  rule id;
  const char* name;
  verdict severity;
  std::string (*describe)(const verdict_thresholds&);
  /// The message when the rule fires on these results, nothing otherwise.
  std::optional<std::string> (*fires)(const context&);
};

std::string percent(double fraction) { return fmt::format("{:g}%", 100 * fraction); }

const rule_definition rules[] = {
    {rule::data_does_not_fit, "data_does_not_fit", verdict::fail,
     [](const verdict_thresholds&) {
       return std::string("the format cannot hold the controller's offline data");
     },
     [](const context& c) -> std::optional<std::string> {
       if (!c.r.unfit) return std::nullopt;
       return c.r.unfit->sentence();
     }},
    {rule::non_finite, "non_finite", verdict::fail,
     [](const verdict_thresholds&) { return std::string("an applied input is not finite"); },
     [](const context& c) -> std::optional<std::string> {
       if (!c.r.non_finite) return std::nullopt;
       return "non-finite applied input";
     }},
    {rule::wraps, "wraps", verdict::fail,
     [](const verdict_thresholds&) {
       return std::string("a fixed-point value wraps (a silently wrong value)");
     },
     [](const context& c) -> std::optional<std::string> {
       if (c.r.events.wraps == 0) return std::nullopt;
       return fmt::format("{} fixed-point wraps", c.r.events.wraps);
     }},
    {rule::invalid_operations, "invalid_operations", verdict::fail,
     [](const verdict_thresholds&) {
       return std::string("a fixed-point operation is invalid (NaN converted, square root of a "
                          "negative number)");
     },
     [](const context& c) -> std::optional<std::string> {
       if (c.r.events.invalid == 0) return std::nullopt;
       return fmt::format("{} invalid fixed-point operations", c.r.events.invalid);
     }},
    {rule::loop_departs, "loop_departs", verdict::fail,
     [](const verdict_thresholds& t) {
       return "the applied u departs from the 50-digit loop by more than " +
              percent(t.fail_divergence) + " of the u range";
     },
     [](const context& c) -> std::optional<std::string> {
       if (!(c.r.loop_u.relative > c.t.fail_divergence)) return std::nullopt;
       return fmt::format("applied u departs from the reference loop by {:.3g} ({:.2g}% of the u "
                          "range, threshold {:g}%)",
                          c.r.loop_u.absolute, 100 * c.r.loop_u.relative,
                          100 * c.t.fail_divergence);
     }},
    {rule::extra_violation, "extra_violation", verdict::fail,
     [](const verdict_thresholds& t) {
       return "an applied move breaks a limit by more than " + percent(t.fail_extra_violation) +
              " of it beyond what the same sweeps do in 50 digits";
     },
     [](const context& c) -> std::optional<std::string> {
       if (!c.r.extra_violation) return std::nullopt;
       return fmt::format("an applied move breaks a limit by more than {:g}% of it beyond what "
                          "the same {} sweeps do in reference precision",
                          100 * c.t.fail_extra_violation, c.max_sweeps);
     }},
    {rule::budget_hits, "budget_hits", verdict::warn,
     [](const verdict_thresholds&) { return std::string("the sweep budget runs out on a step"); },
     [](const context& c) -> std::optional<std::string> {
       if (c.r.budget_hits == 0) return std::nullopt;
       return fmt::format("{} sweeps hit the budget on {} of {} steps", c.max_sweeps,
                          c.r.budget_hits, c.r.steps);
     }},
    {rule::rate_limit_broken, "rate_limit_broken", verdict::warn,
     [](const verdict_thresholds& t) {
       return "an applied move exceeds a rate limit by more than " + percent(t.warn_violation) +
              " of the limit";
     },
     [](const context& c) -> std::optional<std::string> {
       if (!(c.r.worst_du.fraction > c.t.warn_violation)) return std::nullopt;
       return fmt::format("the applied move exceeds {} by {:.3g} ({:.3g}x the limit) at step {}",
                          c.r.worst_du.row, c.r.worst_du.amount, c.r.worst_du.fraction,
                          c.r.worst_du.step);
     }},
    {rule::input_limit_broken, "input_limit_broken", verdict::warn,
     [](const verdict_thresholds& t) {
       return "an applied input exceeds an input limit by more than " + percent(t.warn_violation) +
              " of the limit";
     },
     [](const context& c) -> std::optional<std::string> {
       if (!(c.r.worst_u.fraction > c.t.warn_violation)) return std::nullopt;
       return fmt::format("the applied input exceeds {} by {:.3g} ({:.3g}x the limit) at step {}",
                          c.r.worst_u.row, c.r.worst_u.amount, c.r.worst_u.fraction,
                          c.r.worst_u.step);
     }},
    {rule::saturations, "saturations", verdict::warn,
     [](const verdict_thresholds&) {
       return std::string("a fixed-point value saturates, is divided by zero or overflows a "
                          "checked format");
     },
     [](const context& c) -> std::optional<std::string> {
       const fixed_event_counts& e = c.r.events;
       if (e.saturations + e.divisions_by_zero + e.checked_overflows == 0) return std::nullopt;
       std::string s = fmt::format("{} saturations and {} divisions by zero", e.saturations,
                                   e.divisions_by_zero);
       if (e.checked_overflows > 0)
         s += fmt::format(" ({} checked overflows)", e.checked_overflows);
       return s;
     }},
    {rule::loop_drifts, "loop_drifts", verdict::warn,
     [](const verdict_thresholds& t) {
       return "the applied u departs from the 50-digit loop by more than " +
              percent(t.warn_divergence) + " of the u range";
     },
     [](const context& c) -> std::optional<std::string> {
       if (!(c.r.loop_u.relative > c.t.warn_divergence &&
             c.r.loop_u.relative <= c.t.fail_divergence))
         return std::nullopt;
       return fmt::format("applied u departs from the reference loop by {:.2g}% of the u range",
                          100 * c.r.loop_u.relative);
     }},
    {rule::tolerance_unreachable, "tolerance_unreachable", verdict::warn,
     [](const verdict_thresholds&) {
       return std::string("the stop test's tolerance rounds to 0 in the format");
     },
     [](const context& c) -> std::optional<std::string> {
       if (c.r.unfit || c.r.tolerance_in_type != 0.0) return std::nullopt;
       return "the stop test can never pass in this format";
     }},
};

const rule_definition& definition(rule r) {
  for (const rule_definition& d : rules)
    if (d.id == r) return d;
  return rules[0];
}

} // namespace

const char* to_string(rule r) { return definition(r).name; }
verdict severity(rule r) { return definition(r).severity; }
std::string describe(rule r, const verdict_thresholds& t) { return definition(r).describe(t); }

std::string describe_all(verdict sev, const verdict_thresholds& t) {
  std::vector<std::string> parts;
  for (const rule_definition& d : rules)
    if (d.severity == sev) parts.push_back(d.describe(t));
  std::string s = std::string(to_string(sev)) + " when ";
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) s += i + 1 == parts.size() ? "; or when " : "; when ";
    s += parts[i];
  }
  return s;
}

std::string describe_verdicts(const verdict_thresholds& t) {
  return describe_all(verdict::fail, t) + "; " + describe_all(verdict::warn, t);
}

std::vector<finding> judge(const representation_check& r, int max_sweeps,
                           const verdict_thresholds& t) {
  const context c{r, max_sweeps, t};
  std::vector<finding> out;
  for (const verdict sev : {verdict::fail, verdict::warn})
    for (const rule_definition& d : rules)
      if (d.severity == sev)
        if (auto message = d.fires(c)) out.push_back({d.id, std::move(*message)});
  return out;
}

verdict verdict_of(const std::vector<finding>& findings) {
  verdict v = verdict::pass;
  for (const finding& f : findings)
    if (f.severity_of() == verdict::fail ||
        (f.severity_of() == verdict::warn && v == verdict::pass))
      v = f.severity_of();
  return v;
}

} // namespace qmpc::verify
