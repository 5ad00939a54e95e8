#pragma once
// `qmpc gate`: the CI numerical regression gate. It measures each scenario in each
// representation with the verification engine (no judging of its own), compares the metrics with
// a committed baseline under per-metric tolerances, checks the requirements of a config file, and
// says in one line per metric what got worse and by how much.
//
// A representation is named LABEL=SCALAR or SCALAR (the label is then the scalar): the label is
// what a baseline remembers, so a team that moves its controller from q15.16 to q16.15 keeps
// the label and the gate compares the two formats, listing the format change among the inputs.

#include <qmpc/verify/check.hpp>
#include <qmpc/verify/work.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace qmpc::reports::gate {

inline constexpr int baseline_schema_version = 1;
inline constexpr int config_schema_version = 1;

/// A baseline, a config or a command line that cannot be used: "FILE: FIELD: expected ...".
class gate_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

enum class better { lower, higher };

/// What a metric measures; its default tolerance comes from the kind and the scalar's family.
enum class metric_kind {
  verdict,    ///< 0 pass, 1 warn, 2 fail
  fits,       ///< 1 when the format holds the offline data, 0 otherwise
  divergence, ///< of the 50-digit loop, as a fraction of the range
  bits,       ///< of agreement with the 50-digit loop
  violation,  ///< of a limit by an applied move, as a fraction of the limit
  rate,       ///< a fraction of steps
  sweeps,     ///< Hildreth sweeps
  kkt,        ///< KKT residuals and distance on the exact QP
  events,     ///< fixed-point event counts
  headroom,   ///< least range headroom, in bits
  count,      ///< samples (Monte Carlo)
  cost,       ///< measured on a target: instructions, modelled cycles, bytes
};

struct metric_info {
  std::string_view name;
  metric_kind kind;
  better direction;
  std::string_view description;
};

/// Every metric the gate knows, in the order it reports them.
const std::vector<metric_info>& metrics();
/// nullptr when no metric has that name.
const metric_info* find_metric(std::string_view name);
std::string_view to_string(metric_kind k);
std::optional<metric_kind> kind_named(std::string_view name);

/// Scalar families for the default tolerances.
enum class family { double_precision, single_precision, half_precision, fixed_point };
family family_of(const std::string& scalar);
std::string_view to_string(family f);

struct tolerance {
  double absolute = 0;
  double relative = 0; ///< of |baseline|
  /// The change allowed from `baseline`: the larger of the two.
  [[nodiscard]] double allowed(double baseline) const;
};

/// The default tolerance of a kind of metric in a family of scalars.
tolerance default_tolerance(metric_kind kind, family f);

/// A tolerance set in the config: everywhere, or for a scenario, a representation (label) and a
/// metric or kind of metric; an empty field matches all.
struct tolerance_rule {
  std::string scenario, representation, metric; ///< metric: a metric name or a kind name
  std::optional<double> absolute, relative;
};

/// A requirement holds whatever the baseline says.
struct requirement {
  std::string scenario, representation, metric;
  std::optional<double> at_most, at_least;
};

struct config {
  std::vector<std::string> scalars; ///< representations (LABEL=SCALAR); empty: the defaults
  int steps = -1;                   ///< closed-loop steps; -1: each scenario's own
  int monte_carlo = 0;              ///< samples from each scenario's envelope (0: none)
  std::uint64_t seed = 1;
  /// What-if: one offline entry off by a factor in every representation (check.hpp).
  std::optional<verify::offline_perturbation> perturb;
  std::vector<tolerance_rule> tolerances; ///< applied in order, later ones win
  std::vector<requirement> requirements;
  /// A Cortex-M to measure each representation's step on (qmpc cost): its instruction counts,
  /// modelled cycles and footprint become metrics. Empty: none.
  std::string target;
  bool allow_missing = false; ///< a scenario, representation or metric only in the baseline
  bool allow_new = false;     ///< ... only in this run
};

/// Parses a gate config (JSON, "qmpc_gate": 1); every key is checked, an unknown one refused.
config parse_config(const std::string& text, const std::string& file);

struct representation_spec {
  std::string label, scalar;
};
/// "LABEL=SCALAR" or "SCALAR"; the scalar name is checked (scalar_name_error).
representation_spec parse_representation(const std::string& text);

/// Where and how the numbers were made: a difference is a warning, never a silent pass.
struct environment {
  std::string qmpc, compiler, flags, fp_contract, host;
  friend bool operator==(const environment&, const environment&) = default;
};
/// This program's.
environment this_environment();

struct measured_representation {
  std::string label, scalar;
  std::map<std::string, double> metrics; ///< name -> value (may be +-inf or NaN)
};

struct measured_scenario {
  std::string id;        ///< the file's name without .json: what the baseline remembers
  std::string file;      ///< as given
  std::string name;      ///< the scenario's own
  nlohmann::json inputs; ///< the scenario file's document, as read
  std::vector<measured_representation> representations;
  std::vector<std::string> notes; ///< e.g. Monte Carlo asked for without an envelope
};

struct measurement {
  environment env;
  nlohmann::json settings; ///< steps, monte_carlo, seed
  std::vector<measured_scenario> scenarios;
};

/// The metrics of one representation's check (and its Monte-Carlo samples, when given).
std::map<std::string, double> metrics_of(const verify::representation_check& r,
                                         const std::vector<verify::representation_check>& samples);

/// Measures every scenario file in every representation of the config (threads: workers).
/// progress(done, total) counts closed loops.
measurement measure(const std::vector<std::string>& files, const config& cfg, int threads,
                    const std::function<void(std::size_t, std::size_t)>& progress = {});

/// The work bound of measure() (verify/work.hpp).
verify::work_estimate estimate(const std::vector<std::string>& files, const config& cfg);

/// The baseline document: sorted keys, one metric per line, numbers that read back exactly
/// (non-finite ones as "inf", "-inf", "nan"), no timestamps.
std::string baseline_text(const measurement& m);
/// Reads a baseline (gate_error naming the file and the field).
measurement parse_baseline(const std::string& text, const std::string& file);

enum class outcome {
  unchanged,        ///< the same value
  within_tolerance, ///< moved, by no more than the tolerance
  improved,         ///< better by more than the tolerance: passes
  regressed,        ///< worse by more than the tolerance: fails
  requirement_met,
  requirement_broken, ///< fails
  missing,            ///< in the baseline only: fails unless allowed
  added,              ///< in this run only: fails unless allowed
};
std::string_view to_string(outcome o);

struct finding {
  std::string scenario, representation, metric; ///< metric empty: the whole scenario or rep
  outcome what = outcome::unchanged;
  std::optional<double> baseline, now;
  tolerance tol;    ///< for a comparison
  double limit = 0; ///< for a requirement
  bool fails = false;
  std::string rule;    ///< the rule applied, in words
  std::string message; ///< one line: what changed and by how much
};

struct input_change {
  std::string field; ///< e.g. "solver.max_sweeps", "representation q15.16"
  std::string before, after;
};

struct scenario_changes {
  std::string scenario;
  std::vector<input_change> changes;
};

struct result {
  std::vector<finding> findings; ///< every comparison and requirement, in a fixed order
  std::vector<scenario_changes> changes;
  std::vector<std::string> warnings; ///< environment differences, notes
  [[nodiscard]] bool passed() const;
  [[nodiscard]] std::size_t count(outcome o) const;
};

/// Compares this run with the baseline under the config's tolerances and requirements.
result compare(const measurement& baseline, const measurement& now, const config& cfg);

/// The differences between two scenario documents, field by field ("weights.input_rate[1]").
std::vector<input_change> diff_inputs(const nlohmann::json& before, const nlohmann::json& after);

/// A value as the baseline and the JSON write it: a number, or "inf", "-inf", "nan".
nlohmann::json encode_value(double v);
/// A value for people: an integer as such, else 3 significant digits; "inf", "-inf", "nan".
std::string show_value(double v);

std::string to_text(const result& r);
/// Failures first, then improvements, then a count of what held.
std::string to_markdown(const result& r);
/// One test suite per scenario, one test case per representation and metric.
std::string to_junit(const result& r);
nlohmann::json to_json(const result& r);

} // namespace qmpc::reports::gate
