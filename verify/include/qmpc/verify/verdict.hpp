#pragma once
// Where a verdict and its thresholds come from. Each rule is written once, here and in
// verdict.cpp: its severity, its description with the threshold (which check's text, the
// report's Markdown and HTML all print, from the check's JSON), and the test that fires it with
// the message naming what was found.

#include <cstdint>
#include <string>
#include <vector>

namespace qmpc::verify {

enum class verdict : std::uint8_t { pass, warn, fail };
/// Every verdict, mildest first (a rule's severity is one of those after pass).
inline constexpr verdict verdicts[] = {verdict::pass, verdict::warn, verdict::fail};

constexpr const char* to_string(verdict v) {
  switch (v) {
  case verdict::pass: return "pass";
  case verdict::warn: return "warn";
  case verdict::fail: return "fail";
  }
  return "?";
}

/// The thresholds behind the rules, shown with every verdict.
struct verdict_thresholds {
  double fail_divergence = 0.01; ///< applied u differs from the reference loop by > 1% of range
  double fail_extra_violation = 0.01; ///< violates a limit by > 1% more than the reference does
  double warn_divergence = 0.001;     ///< > 0.1% of range
  double warn_violation = 0.01;       ///< applied move beyond a limit by > 1% of the limit
};

/// The rules, in the order they are checked and reported.
enum class rule : std::uint8_t {
  data_does_not_fit,    ///< fail: the format cannot hold the controller's offline data
  non_finite,           ///< fail: an applied input is not a finite number
  wraps,                ///< fail: a fixed-point value wrapped (silently wrong)
  invalid_operations,   ///< fail: NaN converted to fixed point, square root of a negative number
  loop_departs,         ///< fail: the closed loop departs from the 50-digit loop
  extra_violation,      ///< fail: a limit broken beyond what the same sweeps do in 50 digits
  budget_hits,          ///< warn: the sweep budget ran out
  rate_limit_broken,    ///< warn: an applied move beyond a rate limit
  input_limit_broken,   ///< warn: an applied input beyond an input limit
  saturations,          ///< warn: saturations, divisions by zero, checked overflows
  loop_drifts,          ///< warn: the closed loop drifts from the 50-digit loop
  tolerance_unreachable ///< warn: the stop test's tolerance rounds to 0 in the format
};

inline constexpr rule all_rules[] = {
    rule::data_does_not_fit,  rule::non_finite,        rule::wraps,
    rule::invalid_operations, rule::loop_departs,      rule::extra_violation,
    rule::budget_hits,        rule::rate_limit_broken, rule::input_limit_broken,
    rule::saturations,        rule::loop_drifts,       rule::tolerance_unreachable};

/// A stable identifier ("loop_departs"), for JSON and for configuration keys.
const char* to_string(rule r);
verdict severity(rule r);
/// The rule in words with its threshold, e.g. "the applied u departs from the 50-digit loop by
/// more than 1% of the u range".
std::string describe(rule r, const verdict_thresholds& t);
/// Every rule of a severity, in words, as one sentence: "fail when ...; when ...; or when ...".
std::string describe_all(verdict severity, const verdict_thresholds& t);
/// Every rule, as one sentence: "fail when ...; warn when ..." (what check and report print).
std::string describe_verdicts(const verdict_thresholds& t);

/// A rule that fired, with what was found.
struct finding {
  rule id;
  std::string message;
  [[nodiscard]] verdict severity_of() const { return severity(id); }
};

struct representation_check;

/// The findings on one representation's results, failures first, then warnings (each group in
/// rule order), and the verdict they give.
std::vector<finding> judge(const representation_check& r, int max_sweeps,
                           const verdict_thresholds& t);
verdict verdict_of(const std::vector<finding>& findings);

} // namespace qmpc::verify
