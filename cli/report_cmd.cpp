#include "report_cmd.hpp"

#include "output.hpp"
#include "progress.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/target/recommend.hpp>
#include <qmpc/verify/remedies.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <thread>

namespace qmpc::cli {
std::string run_report(report_request request, std::ostream& out, std::ostream& err,
                       bool progress) {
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
  if (request.remedies && !request.shard.empty())
    throw reports::report_error("--remedies: not with --shard (the comparison is made by the run "
                                "that writes the whole report)");
  std::optional<target::toolchain> tools;
  if (!request.target.empty()) {
    if (!request.shard.empty())
      throw reports::report_error("--target: not with --shard (the recommendation is made by the "
                                  "run that writes the whole report)");
    try {
      (void)target::find_target(request.target);
    } catch (const std::invalid_argument& e) {
      throw reports::report_error("--target: expected " + std::string(e.what()) + ", found '" +
                                  request.target + "'");
    }
    tools = target::find_toolchain(); // before any work
  }
  // where the output goes is refused before any work, not after it
  if (!request.shard.empty()) {
    if (!request.out.empty()) check_output(request.out);
  } else {
    check_output_directory(request.out.empty() ? "qmpc-report" : request.out, "report",
                           "report.json");
  }
  const int threads = s.threads > 0
                          ? s.threads
                          : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  target::recommend_settings rs;
  rs.target = request.target;
  rs.clock_mhz = request.clock_mhz;
  rs.rate_hz = request.rate_hz;
  rs.accuracy = s.accuracy;
  rs.threads = threads;
  const verify::check_settings remedy_settings = reports::check_settings_of(s, s.scalars);
  if (!request.shard.empty()) {
    try {
      s.shard = reports::parse_shard(request.shard);
    } catch (const std::invalid_argument& e) {
      throw reports::report_error(std::string("--shard: ") + e.what());
    }
  }
  // the report's checks (this part's), and the recommendation and the remedies' comparison when
  // asked
  verify::work_estimate work = reports::estimate_report(scenarios, s);
  for (const reports::report_scenario& rsc : scenarios) {
    if (tools) work += target::estimate_recommend(rsc.sc, rs);
    if (request.remedies)
      work += verify::estimate_remedies(rsc.sc, remedy_settings, verify::default_remedies(rsc.sc),
                                        tools.has_value());
  }
  work.lowered_by = "--steps, --monte-carlo or the scenario's solver.max_sweeps";
  if (tools)
    work.lowered_by += "; the recommendation (--target) follows the scenario's simulation.steps";
  verify::require_within(work, request.max_work, "--max-work");
  if (progress) {
    err << "qmpc report: " << work.describe() << "\n";
    s.progress = progress_bar(&err, "qmpc report");
  }
  if (!request.shard.empty()) {
    const std::string path =
        request.out.empty() ? fmt::format("qmpc-part-{}-of-{}.json", s.shard.index, s.shard.count)
                            : request.out;
    // a part is small and exact: no indentation
    write_output(path, reports::compute_report_part(scenarios, s).dump() + "\n", out);
    return path;
  }
  const std::string dir = request.out.empty() ? "qmpc-report" : request.out;
  const std::string library = reports::load_plot_library();
  nlohmann::json report = reports::compute_report(scenarios, s);
  if (tools) {
    for (std::size_t i = 0; i < scenarios.size(); ++i)
      report["scenarios"][i]["recommendation"] =
          target::to_json(target::recommend(scenarios[i].sc, rs));
  }
  if (request.remedies) {
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      const scenario& sc = scenarios[i].sc;
      std::vector<verify::remedy_result> results =
          verify::compare_remedies(sc, remedy_settings, verify::default_remedies(sc), threads);
      if (tools)
        target::measure_remedies(sc, results, parse_scalar_name(s.scalars.front()),
                                 target::find_target(request.target), *tools, threads,
                                 request.clock_mhz);
      report["scenarios"][i]["remedies"] = verify::to_json(results);
      report["scenarios"][i]["provenance"]["remedies"] =
          tools ? "measured: each setting's closed loop judged in 50 digits, and its step counted "
                  "on the target in QEMU"
                : "measured: each setting's closed loop judged in 50 digits";
    }
  }
  write_directory(dir, reports::render_report(report, library));
  return dir;
}

std::string run_merge(const std::vector<std::string>& parts, const std::string& out_dir) {
  std::vector<std::pair<std::string, nlohmann::json>> parsed;
  for (const std::string& path : parts) {
    std::string text;
    try {
      text = read_input_file(path);
    } catch (const input_refusal& r) {
      throw reports::report_error(path + ": (file): expected " + r.what());
    }
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded())
      throw reports::report_error(path + ": (document): expected a qmpc report part (JSON)");
    if (const auto repeated = repeated_json_key(text))
      throw reports::report_error(path + ": " + *repeated + ": expected " + repeated_key_expected);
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
  write_directory(out, reports::render_report(report, library));
  return out;
}

} // namespace qmpc::cli
