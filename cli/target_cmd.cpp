#include "target_cmd.hpp"

#include "output.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/target/recommend.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <thread>

namespace qmpc::cli {
namespace {

std::string target_names() {
  std::string s;
  for (const target::target_spec& t : target::targets()) s += (s.empty() ? "" : ", ") + t.name;
  return s;
}

const target::target_spec& target_named(const std::string& name) {
  try {
    return target::find_target(name);
  } catch (const std::invalid_argument& e) {
    throw target::toolchain_error("--target: expected " + std::string(e.what()) + ", found '" +
                                  name + "'");
  }
}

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
    s += fmt::format("\n{} (step {}, {} after {} sweeps): {} instructions, {:.0f} cycles "
                     "(modelled, {})\n",
                     c.host.name, c.host.step, c.host.status, c.host.sweeps, c.instructions,
                     c.modelled_cycles, to_string(t.core));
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

target_commands::target_commands(CLI::App& app) {
  export_ = app.add_subcommand(
      "export", "Write the scenario's controller for firmware: qmpc_controller.hpp (the offline "
                "data as constant arrays of the exact values the host rounded into the type, and "
                "the entry point) and the portable headers of the step it calls");
  export_->add_option("scenario", scenario_, "scenario file (JSON, qmpc_scenario 1)")->required();
  export_->add_option("--scalar", scalar_,
                      "representation: f64, f32 or a Q format of at most "
                      "32 bits (default q15.16)");
  export_->add_option("--out", out_dir_, "output directory (default qmpc-controller)");

  cost_ = app.add_subcommand(
      "cost", "Measure one representation's controller step on a Cortex-M in QEMU: the exact "
              "instruction count of a step at the closed loop's unconstrained, constrained and "
              "worst-sweeps states, by function and instruction class, modelled cycles, "
              "footprint, and the target's answer compared bit for bit with the host's");
  cost_->add_option("scenario", scenario_, "scenario file (JSON, qmpc_scenario 1)")->required();
  cost_->add_option("--scalar", scalar_, "representation (default q15.16)");
  cost_->add_option("--target", target_, "one of " + target_names() + " (default cortex-m4f)");
  cost_->add_option("--sweeps", sweeps_, "sweep budget instead of the scenario's")
      ->check(CLI::Range(1, 1000000));
  cost_->add_flag("--warm-start", warm_, "start each step's sweeps from the previous lambda");
  cost_->add_flag("--json", json_, "print every number as JSON");
  cost_->add_option("--output", output_, "write the output to this file instead of stdout");

  recommend_ = app.add_subcommand(
      "recommend", "Float or fixed point for this target: every candidate judged over the closed "
                   "loop at the scenario's budget and at the budget the accuracy needs, cold and "
                   "warm started; the accurate ones measured on the target; a ranked table and "
                   "a recommendation with its reasons");
  recommend_->add_option("scenario", scenario_, "scenario file (JSON, qmpc_scenario 1)")
      ->required();
  recommend_->add_option("--target", target_, "one of " + target_names() + " (default cortex-m4f)");
  recommend_
      ->add_option("--clock-mhz", clock_mhz_,
                   "the part's clock (default: M0+ 48, M3 72, M4F 168, M7 216)")
      ->check(CLI::PositiveNumber);
  recommend_->add_option("--rate-hz", rate_hz_, "control rate (default 250)")
      ->check(CLI::PositiveNumber);
  recommend_
      ->add_option("--accuracy", accuracy_,
                   "applied move within this fraction of the smallest rate limit of the exact "
                   "optimum (default 0.01)")
      ->check(CLI::Range(1e-12, 1e6));
  recommend_->add_option("--threads", threads_, "worker threads (default: one per core)")
      ->check(CLI::Range(1, 256));
  recommend_->add_flag("--json", json_, "print every number as JSON");
  recommend_->add_option("--output", output_, "write the output to this file instead of stdout");
}

bool target_commands::parsed() const {
  return export_->parsed() || cost_->parsed() || recommend_->parsed();
}

int target_commands::run(std::ostream& out, std::ostream& err) {
  const scalar_spec spec = parse_scalar_name(scalar_);
  if (export_->parsed()) {
    (void)target::target_type(spec); // refused before any work
    const scenario sc = load_scenario(scenario_);
    for (const auto& w : sc.warnings) err << "qmpc: warning: " << w << '\n';
    std::vector<std::pair<std::string, std::string>> files;
    for (const auto& f : target::export_controller(sc, spec)) files.emplace_back(f.path, f.content);
    const std::string dir = out_dir_.empty() ? "qmpc-controller" : out_dir_;
    write_directory(dir, files, "export", "qmpc_controller.hpp");
    out << "qmpc: wrote " << dir << "\n";
    return 0;
  }
  const target::target_spec& t = target_named(target_);
  const scenario sc = load_scenario(scenario_);
  for (const auto& w : sc.warnings) err << "qmpc: warning: " << w << '\n';
  const target::toolchain tools = target::find_toolchain();
  std::string text;
  if (cost_->parsed()) {
    (void)target::target_type(spec);
    target::measure_options o;
    o.max_sweeps = sweeps_;
    if (warm_) o.warm_start = true;
    const target::measurement m = target::measure_step(sc, spec, t, tools, o);
    text = json_ ? target::to_json(m).dump(2) + "\n" : cost_text(m, t);
    write_output(output_.empty() ? "-" : output_, text, out);
    return m.bits_match ? 0 : 1;
  }
  target::recommend_settings rs;
  rs.target = t.name;
  rs.clock_mhz = clock_mhz_;
  rs.rate_hz = rate_hz_;
  rs.accuracy = accuracy_;
  rs.threads =
      threads_ > 0 ? threads_ : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const target::recommendation r = target::recommend(sc, rs);
  text = json_ ? target::to_json(r).dump(2) + "\n" : target::to_text(r);
  write_output(output_.empty() ? "-" : output_, text, out);
  return 0;
}

} // namespace qmpc::cli
