#include "gate_cmd.hpp"

#include "output.hpp"
#include "progress.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/reports/gate.hpp>
#include <qmpc/reports/report.hpp>

#include <cerrno>
#include <thread>

namespace qmpc::cli {
namespace {

namespace gate = reports::gate;

/// The whole file, or nullopt when it does not exist; gate_error when it cannot be read.
std::optional<std::string> read_if_present(const std::string& path, const std::string& what) {
  try {
    return read_input_file(path);
  } catch (const input_refusal& r) {
    if (r.error() == ENOENT) return std::nullopt;
    throw gate::gate_error(path + ": (" + what + "): expected " + r.what());
  }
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
  std::string replaced_warning;
  if (const auto text = read_if_present(request.baseline, "baseline")) {
    try {
      baseline = gate::parse_baseline(*text, request.baseline);
    } catch (const gate::gate_error& e) {
      if (!request.update_baseline) throw;
      // an unreadable or older baseline is what --update-baseline replaces (said once the
      // other input is known to be good)
      replaced_warning = std::string("qmpc: warning: ") + e.what() + "; it is replaced\n";
    }
  } else if (!request.update_baseline) {
    throw gate::gate_error(request.baseline +
                           ": (baseline): expected a baseline file, found none; make one with "
                           "--update-baseline and commit it");
  }
  for (const auto& f : request.scenarios) (void)load_scenario(f); // bad input before any work
  // and every output that would be refused: none is written unless all can be
  if (request.update_baseline) {
    check_output(request.baseline);
  } else {
    for (const std::string* path : {&request.junit, &request.markdown, &request.json})
      if (!path->empty()) check_output(*path);
  }

  err << replaced_warning;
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
