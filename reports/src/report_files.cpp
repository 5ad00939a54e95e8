// The files of a report directory, and the plotting library that index.html carries.

#include "report_internal.hpp"

#include <qmpc/reports/report.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

#ifndef QMPC_PLOT_LIBRARY_DIR
#define QMPC_PLOT_LIBRARY_DIR ""
#endif

namespace qmpc::reports {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

} // namespace

report_files render_report(const nlohmann::json& report, const std::string& plot_library) {
  using namespace detail;
  const doc::document d = build_document(report);
  report_files files;
  files.emplace_back("report.json", report_json_text(report));
  files.emplace_back("report.md", doc::to_markdown(d));
  files.emplace_back("index.html", doc::to_html(d, plot_library));
  const json& scs = report.at("scenarios");
  for (std::size_t s = 0; s < scs.size(); ++s) {
    files.emplace_back(csv_prefix(s) + "-trajectories.csv", trajectories_csv(scs[s]));
    files.emplace_back(csv_prefix(s) + "-steps.csv", steps_csv(scs[s]));
    if (!scs[s].at("precision_sweep").empty())
      files.emplace_back(csv_prefix(s) + "-precision-sweep.csv",
                         sweep_csv(scs[s].at("precision_sweep")));
    if (!scs[s].at("monte_carlo").is_null())
      files.emplace_back(csv_prefix(s) + "-monte-carlo.csv",
                         monte_carlo_csv(scs[s].at("monte_carlo")));
  }
  return files;
}

std::string load_plot_library(const std::string& dir) {
  std::string base = dir;
  if (base.empty()) {
    const char* env = std::getenv("QMPC_PLOT_LIBRARY_DIR");
    base = env != nullptr && *env != '\0' ? env : QMPC_PLOT_LIBRARY_DIR;
  }
  std::string lib;
  for (const char* file : {"vega/build/vega.min.js", "vega-lite/build/vega-lite.min.js"}) {
    const std::string path = base + "/" + file;
    const std::string text = read_file(path);
    if (text.empty())
      throw report_error(path + ": (plotting library): expected the Vega/Vega-Lite build; run "
                                "scripts/setup (npm ci) or set QMPC_PLOT_LIBRARY_DIR");
    lib += text + "\n";
  }
  return lib;
}

} // namespace qmpc::reports
