#include "gate_cmd.hpp"

#include "output.hpp"
#include "progress.hpp"

#include <qmpc/reports/gate.hpp>
#include <qmpc/reports/report.hpp>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

namespace qmpc::cli {
namespace {

namespace gate = reports::gate;

/// The whole file, or nullopt when it does not exist; gate_error when it cannot be read.
std::optional<std::string> read_if_present(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (errno == ENOENT) return std::nullopt;
    throw gate::gate_error(path + ": (" + what + "): expected a readable file (" +
                           std::strerror(errno) + ")");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

} // namespace

int run_gate(const gate_request& request, std::ostream& out, std::ostream& err, bool progress) {
  gate::config cfg;
  if (!request.config.empty()) {
    const auto text = read_if_present(request.config, "config");
    if (!text)
      throw gate::gate_error(request.config + ": (config): expected a gate config file, found "
                                              "none");
    cfg = gate::parse_config(*text, request.config);
  }
  if (!request.scalars.empty()) cfg.scalars = request.scalars;
  for (const auto& s : cfg.scalars) (void)gate::parse_representation(s);
  // the baseline is read before any work: a missing or broken one is an input error
  std::optional<gate::measurement> baseline;
  if (const auto text = read_if_present(request.baseline, "baseline")) {
    try {
      baseline = gate::parse_baseline(*text, request.baseline);
    } catch (const gate::gate_error& e) {
      if (!request.update_baseline) throw;
      // an unreadable or older baseline is what --update-baseline replaces
      err << "qmpc: warning: " << e.what() << "; it is replaced\n";
    }
  } else if (!request.update_baseline) {
    throw gate::gate_error(request.baseline +
                           ": (baseline): expected a baseline file, found none; make one with "
                           "--update-baseline and commit it");
  }
  for (const auto& f : request.scenarios) (void)load_scenario(f); // bad input before any work

  const verify::work_estimate work = gate::estimate(request.scenarios, cfg);
  verify::require_within(work, request.max_work, "--max-work");
  std::function<void(std::size_t, std::size_t)> bar;
  if (progress) {
    err << "qmpc gate: " << work.describe() << "\n";
    bar = progress_bar(&err, "qmpc gate");
  }
  const int threads = request.threads > 0
                          ? request.threads
                          : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const gate::measurement now = gate::measure(request.scenarios, cfg, threads, bar);

  if (request.update_baseline) {
    // what the new baseline changes, for the reviewer of its diff
    if (baseline) out << gate::to_text(gate::compare(*baseline, now, cfg));
    write_output(request.baseline, gate::baseline_text(now), out);
    out << "qmpc gate: wrote the baseline " << request.baseline << "\n";
    return 0;
  }
  const gate::result r = gate::compare(*baseline, now, cfg);
  // every output is made before any is written
  std::vector<std::pair<std::string, std::string>> files;
  if (!request.junit.empty()) files.emplace_back(request.junit, gate::to_junit(r));
  if (!request.markdown.empty()) files.emplace_back(request.markdown, gate::to_markdown(r));
  if (!request.json.empty()) files.emplace_back(request.json, gate::to_json(r).dump(2) + "\n");
  for (const auto& [path, text] : files) write_output(path, text, out);
  out << gate::to_text(r);
  return r.passed() ? 0 : 1;
}

} // namespace qmpc::cli
