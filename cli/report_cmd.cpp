#include "report_cmd.hpp"

#include "output.hpp"

#include <qmpc/numerics/scalar_names.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace qmpc::cli {
namespace {

/// A one-line progress bar, redrawn in place.
class progress_bar {
public:
  explicit progress_bar(std::ostream* out) : out_(out) {}
  void operator()(std::size_t done, std::size_t total) const {
    if (out_ == nullptr || total == 0) return;
    constexpr std::size_t width = 30;
    const std::size_t filled = done * width / total;
    *out_ << "\rqmpc report: [" << std::string(filled, '#') << std::string(width - filled, '.')
          << "] " << done << "/" << total << " runs" << (done == total ? "\n" : "") << std::flush;
  }

private:
  std::ostream* out_;
};

} // namespace

std::string run_report(report_request request, std::ostream& err, bool progress) {
  reports::report_settings& s = request.settings;
  s.precision_sweep =
      request.no_precision_sweep ? std::vector<std::string>{} : word_splits(request.sweep_word);
  std::vector<reports::report_scenario> scenarios;
  for (const std::string& path : request.scenarios) {
    scenarios.push_back(reports::load_report_scenario(path));
    for (const auto& w : scenarios.back().sc.warnings) {
      std::string line = w;
      std::replace(line.begin(), line.end(), '\n', ' ');
      err << "qmpc: warning: " << line << '\n';
    }
  }
  if (progress) s.progress = progress_bar(&err);
  if (!request.shard.empty()) {
    try {
      s.shard = reports::parse_shard(request.shard);
    } catch (const std::invalid_argument& e) {
      throw reports::report_error(std::string("--shard: ") + e.what());
    }
    const std::string out =
        request.out.empty() ? fmt::format("qmpc-part-{}-of-{}.json", s.shard.index, s.shard.count)
                            : request.out;
    // a part is small and exact: no indentation
    write_file_atomically(out, reports::compute_report_part(scenarios, s).dump() + "\n");
    return out;
  }
  const std::string out = request.out.empty() ? "qmpc-report" : request.out;
  const std::string library = reports::load_plot_library();
  const nlohmann::json report = reports::compute_report(scenarios, s);
  write_directory_atomically(out, reports::render_report(report, library));
  return out;
}

std::string run_merge(const std::vector<std::string>& parts, const std::string& out_dir) {
  std::vector<std::pair<std::string, nlohmann::json>> parsed;
  for (const std::string& path : parts) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw reports::report_error(path + ": (file): expected a readable file");
    std::ostringstream ss;
    ss << in.rdbuf();
    nlohmann::json j = nlohmann::json::parse(ss.str(), nullptr, false);
    if (j.is_discarded())
      throw reports::report_error(path + ": (document): expected a qmpc report part (JSON)");
    parsed.emplace_back(path, std::move(j));
  }
  const std::string library = reports::load_plot_library();
  nlohmann::json report;
  try {
    report = reports::merge_report_parts(parsed);
  } catch (const nlohmann::json::exception& e) {
    throw reports::report_error(std::string("merge: a part has the wrong shape (") + e.what() +
                                "); expected parts written by qmpc report --shard");
  }
  const std::string out = out_dir.empty() ? "qmpc-report" : out_dir;
  write_directory_atomically(out, reports::render_report(report, library));
  return out;
}

} // namespace qmpc::cli
