// The text of a check, for people.

#include "document.hpp"
#include "report_internal.hpp"

#include <qmpc/reports/text.hpp>
#include <qmpc/verify/remedies.hpp>

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace qmpc::reports {
namespace {

using namespace qmpc::verify;

std::string reference_line(const check_report& r) {
  // an infeasible QP has no optimum to certify: its residuals are said, not called a certificate
  const std::string exact =
      r.infeasible_steps > 0
          ? fmt::format("exact optimum by active set, KKT residuals up to {:.1e}; {} of the "
                        "constrained steps infeasible: no move meets every limit, and the "
                        "distances there are to the active set's last point",
                        r.reference_kkt_worst, r.infeasible_steps)
          : fmt::format("exact optimum by active set, certified by KKT residuals <= {:.1e}",
                        r.reference_kkt_worst);
  return fmt::format(
      "reference (50 digits, {}): {} of {} steps constrained{}; to bring "
      "the applied move within {:g}% of the smallest rate limit Hildreth needs {:.0f} sweeps "
      "(median), {:.0f} (90th percentile), {:.0f} (worst){}\n",
      exact, r.constrained_steps, r.reference_y.size(),
      r.degenerate_steps > 0 ? fmt::format(" ({} degenerate)", r.degenerate_steps) : "",
      100 * r.settings.accuracy, r.sweeps_needed.p50, r.sweeps_needed.p90, r.sweeps_needed.max,
      r.sweeps_needed_capped > 0 ? fmt::format("; {} steps did not get there within the cap of {}",
                                               r.sweeps_needed_capped, r.settings.sweep_cap)
                                 : "");
}

std::string verdict_word(verdict v) {
  switch (v) {
  case verdict::pass: return "PASS";
  case verdict::warn: return "WARN";
  case verdict::fail: return "FAIL";
  }
  return "?";
}

std::string numbers(const representation_check& c) {
  std::string out;
  out += fmt::format("  KKT on the exact QP (worst step): stationarity {:.3g}, primal {:.3g}, "
                     "dual {:.3g}, complementarity {:.3g}; distance to the optimum {:.3g}\n",
                     c.worst_kkt.stationarity, c.worst_kkt.primal_violation,
                     c.worst_kkt.dual_violation, c.worst_kkt.complementarity,
                     c.worst_distance_to_optimum);
  out += "  applied moves: ";
  // a move or input that is not a number meets no limit: its violation is NaN, not 0
  const auto not_a_number = [](const char* what, const auto& w) {
    return fmt::format("{} not a number ({}, step {}: the applied value is not finite)", what,
                       w.row, w.step);
  };
  if (std::isnan(c.worst_du.amount))
    out += not_a_number("worst rate violation", c.worst_du);
  else
    out +=
        c.worst_du.amount > 0
            ? fmt::format("worst rate violation {:.3g} ({}, {:.3g}x the limit, step {})",
                          c.worst_du.amount, c.worst_du.row, c.worst_du.fraction, c.worst_du.step)
            : std::string("within the rate limits");
  if (std::isnan(c.worst_u.amount))
    out += "; " + not_a_number("worst input violation", c.worst_u);
  else
    out += c.worst_u.amount > 0
               ? fmt::format("; worst input violation {:.3g} ({}, {:.3g}x, step {})",
                             c.worst_u.amount, c.worst_u.row, c.worst_u.fraction, c.worst_u.step)
               : std::string("; within the input limits");
  out += "\n";
  out += fmt::format("  convergence: budget hit on {} of {} steps ({:.1f}%); sweeps median {:.0f}, "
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
                     "invalid, {} checked overflows\n",
                     c.events.saturations, c.events.wraps, c.events.divisions_by_zero,
                     c.events.invalid, c.events.checked_overflows);
  double tight = std::numeric_limits<double>::infinity();
  std::string tight_name;
  for (const range_entry& e : c.ranges)
    if (e.headroom_bits < tight) {
      tight = e.headroom_bits;
      tight_name = e.range.name;
    }
  if (std::isfinite(tight))
    out +=
        fmt::format("  ranges (measured): least headroom {:.1f} bits, in {}\n", tight, tight_name);
  return out;
}

} // namespace

std::string to_text(const check_report& r) {
  std::string out = fmt::format("{} ({})\n", r.name, r.file);
  out += r.steps == 0 ? std::string("the single QP at the scenario's state")
                      : fmt::format("closed loop, {} steps", r.steps);
  out += fmt::format("; Hildreth with {} sweeps, tolerance {:g}\n", r.max_sweeps, r.tolerance);
  for (const auto& o : r.options) out += "option in force: " + o + "\n";
  out += reference_line(r);
  out += "verdicts: " + describe_verdicts(r.thresholds) + "\n";
  for (const representation_check& c : r.representations) {
    out += fmt::format("\n{}: {}", c.scalar, verdict_word(c.result));
    if (!c.findings.empty()) out += " - " + c.findings.front().message;
    out += "\n";
    for (std::size_t i = 1; i < c.findings.size(); ++i)
      out += "  also: " + c.findings[i].message + "\n";
    if (!c.unfit) out += numbers(c);
    for (const auto& w : c.warnings) out += "  warning: " + w + "\n";
  }
  return out;
}

std::string to_text(const std::vector<verify::remedy_result>& results) {
  if (results.empty()) return "";
  const check_report& first = results.front().report;
  return fmt::format("remedies on {} ({} steps; accuracy {:g}% of the smallest rate limit; budget "
                     "{} sweeps; the same engine and thresholds for every setting)\n\n",
                     first.file, first.steps, 100 * first.settings.accuracy, first.max_sweeps) +
         doc::to_plain_text(detail::remedies_table(verify::to_json(results)));
}

} // namespace qmpc::reports
