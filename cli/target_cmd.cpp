// The target commands (target_cmd.hpp), run on a request app.cpp fills in.

#include "target_cmd.hpp"

#include "output.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/target/recommend.hpp>
#include <qmpc/verify/work.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <thread>

namespace qmpc::cli {

const target::target_spec& target_named(const std::string& name) {
  try {
    return target::find_target(name);
  } catch (const std::invalid_argument& e) {
    throw target::toolchain_error("--target: expected " + std::string(e.what()) + ", found '" +
                                  name + "'");
  }
}

namespace {

/// A function's name without its template arguments and parameters ("qmpc::controller_step<>").
std::string short_name(std::string f) {
  const std::string anonymous = "(anonymous namespace)";
  for (auto at = f.find(anonymous); at != std::string::npos; at = f.find(anonymous))
    f.replace(at, anonymous.size(), "{anonymous}");
  std::string out;
  int depth = 0;
  for (const char c : f) {
    if (c == '(' && depth == 0) break;
    if (c == '<' && depth++ == 0) out += "<>";
    if (c == '>') --depth;
    if (depth == 0 && c != '>') out += c;
  }
  return out;
}

std::string cost_text(const target::measurement& m, const target::target_spec& t) {
  std::string s =
      fmt::format("{} on {} (QEMU {}): {}\n{}; {}\n", m.representation, t.name, t.machine,
                  m.bits_match ? "the target computes the host's bits"
                               : "THE TARGET'S ANSWER DIFFERS FROM THE HOST'S",
                  m.compiler, m.qemu);
  s += fmt::format("footprint: step code {} B, offline data {} B (flash), workspace {} B (RAM)\n",
                   m.size.code_bytes, m.size.data_bytes, m.size.workspace_bytes);
  for (const target::case_cost& c : m.cases) {
    const std::string computed =
        c.host.computed_sweeps < c.host.sweeps
            ? fmt::format(", {0} computed: sweep {0} changed no multiplier, and the rest would "
                          "repeat it",
                          c.host.computed_sweeps)
            : std::string();
    s += fmt::format("\n{} (step {}, {} after {} sweeps{}): {} instructions, {:.0f} cycles "
                     "(modelled, {})\n",
                     c.host.name, c.host.step, c.host.status, c.host.sweeps, computed,
                     c.instructions, c.modelled_cycles, to_string(t.core));
    if (!c.bits_match) s += "  mismatch: " + c.mismatch + "\n";
    std::vector<std::pair<std::uint64_t, std::string>> fns;
    for (const auto& [f, n] : c.functions) fns.emplace_back(n, f);
    std::sort(fns.rbegin(), fns.rend());
    for (const auto& [n, f] : fns)
      s += fmt::format("  {:>10} {:5.1f}%  {}\n", n,
                       100.0 * static_cast<double>(n) / static_cast<double>(c.instructions),
                       short_name(f));
    s += "  by class:";
    for (const auto& [cls, n] : c.classes) s += fmt::format(" {} {},", cls, n);
    s.back() = '\n';
  }
  s += fmt::format("\nmeasured in {:.1f} s\n", m.seconds);
  return s;
}

} // namespace

int run_target_command(const target_request& r, std::ostream& out, std::ostream& err) {
  const scalar_spec spec = parse_scalar_name(r.scalar);
  if (r.what == target_request::command::export_controller) {
    (void)target::target_type(spec); // refused before any work
    const scenario sc = load_scenario(r.scenario);
    for (const auto& w : sc.warnings) err << "qmpc: warning: " << w << '\n';
    std::vector<std::pair<std::string, std::string>> files;
    for (const auto& f : target::export_controller(sc, spec)) files.emplace_back(f.path, f.content);
    const std::string dir = r.out_dir.empty() ? "qmpc-controller" : r.out_dir;
    write_directory(dir, files, "export", "qmpc_controller.hpp");
    out << "qmpc: wrote " << dir << "\n";
    return 0;
  }
  const target::target_spec& t = target_named(r.target);
  const scenario sc = load_scenario(r.scenario);
  for (const auto& w : sc.warnings) err << "qmpc: warning: " << w << '\n';
  if (!r.output.empty()) check_output(r.output); // refused before any work, not after it
  const target::toolchain tools = target::find_toolchain();
  std::string text;
  if (r.what == target_request::command::cost) {
    (void)target::target_type(spec);
    target::measure_options o;
    o.max_sweeps = r.sweeps;
    if (r.warm_start) o.warm_start = true;
    const target::measurement m = target::measure_step(sc, spec, t, tools, o);
    text = r.json ? target::to_json(m).dump(2) + "\n" : cost_text(m, t);
    write_output(r.output.empty() ? "-" : r.output, text, out);
    return m.bits_match ? 0 : 1;
  }
  target::recommend_settings rs;
  rs.target = t.name;
  rs.clock_mhz = r.clock_mhz;
  rs.rate_hz = r.rate_hz;
  rs.accuracy = r.accuracy;
  rs.monte_carlo = r.monte_carlo;
  rs.seed = r.seed;
  rs.require_proven = r.require_proven;
  rs.threads = r.threads > 0 ? r.threads
                             : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  verify::require_within(target::estimate_recommend(sc, rs), r.max_work, "--max-work");
  const target::recommendation rec = target::recommend(sc, rs);
  text = r.json ? target::to_json(rec).dump(2) + "\n" : target::to_text(rec);
  write_output(r.output.empty() ? "-" : r.output, text, out);
  return 0;
}

} // namespace qmpc::cli
