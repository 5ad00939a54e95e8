#pragma once
// `qmpc report`: the accuracy report of one or more scenarios in every representation.
//
// A report is computed in parts (shards) and merged: a run on one machine computes the single
// part 1/1 and merges it, a run split across machines computes parts K/N that `qmpc merge`
// combines. Both paths go through the same merge, from the same JSON, so they write the same
// report.json byte for byte. The HTML, Markdown and CSV forms are rendered from report.json
// alone.

#include <qmpc/core/scenario.hpp>
#include <qmpc/verify/check.hpp>
#include <qmpc/verify/work.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qmpc::reports {

inline constexpr int report_schema_version = 1;

/// Part K of N (1-based): Monte-Carlo sample i belongs to part (i mod N) + 1; part 1 also
/// carries the nominal run and the precision sweep.
struct shard_spec {
  int index = 1;
  int count = 1;
};

/// Parses "K/N" (1 <= K <= N <= 100000); throws std::invalid_argument naming what was expected.
shard_spec parse_shard(const std::string& text);

/// The fixed-point formats of the default precision sweep: every split of a 32-bit word.
std::vector<std::string> default_precision_sweep();

struct report_settings {
  std::vector<std::string> scalars = {"f64", "f32", "q15.16", "q7.24"};
  int steps = -1;         ///< closed-loop steps; -1: each scenario's own
  int monte_carlo = 0;    ///< samples drawn from each scenario's envelope (0: none)
  std::uint64_t seed = 1; ///< Monte-Carlo seed
  std::vector<std::string> precision_sweep = default_precision_sweep(); ///< empty: no sweep
  int sweep_cap = 20000;  ///< see verify::check_settings
  double accuracy = 0.01; ///< see verify::check_settings
  int threads = 0;        ///< worker threads for Monte Carlo; 0: one per core
  shard_spec shard;
  /// Called after each unit of work (done, total), from the calling thread; may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// A scenario and the fingerprint of the bytes it was read from.
struct report_scenario {
  scenario sc;
  std::string fingerprint;
};

/// 64-bit FNV-1a of `bytes`, as 16 hex digits: identifies the input a part was computed from.
std::string fingerprint_of(const std::string& bytes);

/// The check engine's settings that the report's settings imply, for these representations.
verify::check_settings check_settings_of(const report_settings& s,
                                         std::vector<std::string> scalars);

/// Reads and parses a scenario file for a report (scenario_error on failure).
report_scenario load_report_scenario(const std::string& path);

/// A part that cannot be merged, or a report that cannot be made: "WHERE: FIELD: expected ...".
class report_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// The bound on the work of part settings.shard of the report (verify/work.hpp).
verify::work_estimate estimate_report(const std::vector<report_scenario>& scenarios,
                                      const report_settings& settings);

/// Computes part settings.shard of the report (throws scenario_error when --monte-carlo is
/// asked for and a scenario has no envelope).
nlohmann::json compute_report_part(const std::vector<report_scenario>& scenarios,
                                   const report_settings& settings);

/// Merges parts 1..N of one report (each exactly once, same settings and inputs), given as
/// (name for messages, parsed JSON). Throws report_error naming the part and the field.
nlohmann::json merge_report_parts(const std::vector<std::pair<std::string, nlohmann::json>>& parts);

/// The whole report in one process: part 1/1, through JSON text, merged.
nlohmann::json compute_report(const std::vector<report_scenario>& scenarios,
                              report_settings settings);

/// report.json's text (2-space indent, keys in a fixed order, trailing newline).
std::string report_json_text(const nlohmann::json& report);

/// The files of a report directory: name -> content.
using report_files = std::vector<std::pair<std::string, std::string>>;

/// Renders report.json, report.md, index.html and the CSV files. `plot_library` is the
/// JavaScript inlined into index.html (Vega, then Vega-Lite).
report_files render_report(const nlohmann::json& report, const std::string& plot_library);

/// Escapes text for HTML element content and attribute values.
std::string html_escape(const std::string& text);
/// Escapes text for Markdown (table cells included): no markup, no raw HTML survives.
std::string markdown_escape(const std::string& text);

/// Where the plotting library is read from: $QMPC_PLOT_LIBRARY_DIR when set; else the copy an
/// installed program carries (<prefix>/share/qmpc/plot beside <prefix>/bin); else the
/// node_modules directory set at build time.
std::string plot_library_dir();

/// Reads the plotting library (vega.min.js, vega-lite.min.js) from `dir`, or from
/// plot_library_dir(); throws report_error naming the missing file and how to install it.
std::string load_plot_library(const std::string& dir = "");

} // namespace qmpc::reports
