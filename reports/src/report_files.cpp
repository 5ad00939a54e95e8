// The files of a report directory, and the plotting library that index.html carries.

#include "report_internal.hpp"

#include <qmpc/reports/report.hpp>

#include <cstdlib>
#include <filesystem>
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

namespace {

constexpr const char* plot_files[] = {"vega/build/vega.min.js", "vega-lite/build/vega-lite.min.js"};

/// The installed layout: <prefix>/bin/qmpc and <prefix>/share/qmpc/plot/.
std::string installed_plot_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  return (exe.parent_path().parent_path() / "share" / "qmpc" / "plot").string();
}

bool has_plot_files(const std::string& dir) {
  for (const char* file : plot_files)
    if (!std::filesystem::is_regular_file(std::filesystem::path(dir) / file)) return false;
  return true;
}

} // namespace

std::string plot_library_dir() {
  const char* env = std::getenv("QMPC_PLOT_LIBRARY_DIR");
  if (env != nullptr && *env != '\0') return env;
  // an installed program carries its own copy; a build tree uses the source tree's node_modules
  if (const std::string installed = installed_plot_dir(); has_plot_files(installed))
    return installed;
  return QMPC_PLOT_LIBRARY_DIR;
}

std::string load_plot_library(const std::string& dir) {
  const std::string base = dir.empty() ? plot_library_dir() : dir;
  std::string lib;
  for (const char* file : plot_files) {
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
