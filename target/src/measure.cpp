// The step measured on a target (measure.hpp): export, cross-compile, run in QEMU with the
// counting plugin, compare the answer bit for bit, read the footprint from the ELF's symbols.

#include "embedded.hpp"
#include "process.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/verify/cancel.hpp>
#include <qmpc/verify/check.hpp>
#include <qmpc/verify/runner.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <cxxabi.h>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#ifndef QMPC_TARGET_BUILD_DIR
#error "QMPC_TARGET_BUILD_DIR: the build tree's target directory, set by target/CMakeLists.txt"
#endif

namespace qmpc::target {
namespace fs = std::filesystem;
namespace {

const char* install_hint =
    "install them with scripts/setup (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi "
    "libstdc++-arm-none-eabi-dev qemu-system-arm)";

std::string on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / program;
    std::error_code ec;
    if (fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0) return p.string();
  }
  return {};
}

bool holds_runtime(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "qmpc_qemu_count.so", ec) &&
         fs::is_regular_file(dir / "qmpc_rt.h", ec);
}

/// QMPC_TARGET_DIR, then <program>/../lib/qmpc/target (installed), then the build tree.
std::string find_target_dir() {
  if (const char* env = std::getenv("QMPC_TARGET_DIR"); env != nullptr && *env != '\0') {
    if (!holds_runtime(env))
      throw toolchain_error(std::string("QMPC_TARGET_DIR=") + env +
                            ": expected a directory holding qmpc_qemu_count.so and qmpc_rt.h");
    return env;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "lib" / "qmpc" / "target";
    if (holds_runtime(installed)) return installed.string();
  }
  if (holds_runtime(QMPC_TARGET_BUILD_DIR)) return QMPC_TARGET_BUILD_DIR;
  throw toolchain_error(
      "qmpc's target runtime and QEMU plugin were not found (built when arm-none-eabi-gcc is "
      "present at configure time; " +
      std::string(install_hint) + ", then build qmpc again)");
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

/// Values of the type in the cases header, from raw bits.
std::string scalars(const scalar_spec& spec, const std::vector<std::int64_t>& raw) {
  if (raw.empty()) return "{}";
  std::string out = "{";
  for (std::size_t i = 0; i < raw.size(); ++i)
    out += (i > 0 ? ", " : "") + value_literal(spec, raw[i], "qmpc_controller::data::raw");
  return out + "}";
}

std::string cases_header(const scalar_spec& spec, const std::vector<step_case>& cases) {
  std::string h =
      "// The states the host recorded in its closed loop, one per measured step. Generated.\n"
      "#pragma once\n#include \"qmpc_controller.hpp\"\n\nnamespace qmpc_measure {\n"
      "using qmpc_controller::at_least_one;\nusing qmpc_controller::scalar;\n"
      "struct step_case {\n"
      "  scalar xm_prev[at_least_one(qmpc_controller::n)];\n"
      "  scalar u_prev[at_least_one(qmpc_controller::p)];\n"
      "  scalar lambda[at_least_one(qmpc_controller::m)];\n"
      "  scalar xm[at_least_one(qmpc_controller::n)];\n"
      "  scalar r[at_least_one(qmpc_controller::q)];\n};\n";
  h += fmt::format("inline constexpr unsigned case_count = {};\n", cases.size());
  h += "inline constexpr step_case cases[] = {\n";
  for (const step_case& c : cases)
    h += fmt::format("    // {}: step {} of the closed loop, {} after {} sweeps on the host "
                     "({} computed)\n"
                     "    {{{}, {}, {}, {}, {}}},\n",
                     c.name, c.step, c.status, c.sweeps, c.computed_sweeps,
                     scalars(spec, c.xm_prev), scalars(spec, c.u_prev),
                     scalars(spec, c.lambda_before), scalars(spec, c.xm), scalars(spec, c.r));
  return h + "};\n} // namespace qmpc_measure\n";
}

void write_file(const fs::path& p, const std::string& content) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << content;
  if (!out) throw toolchain_error(p.string() + ": could not be written");
}

/// A directory under the system's temporary directory, removed with this object.
class scratch_dir {
public:
  scratch_dir() {
    std::string tmpl = (fs::temp_directory_path() / "qmpc-target-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr)
      throw toolchain_error("could not make a temporary directory in " +
                            fs::temp_directory_path().string());
    path_ = tmpl;
  }
  ~scratch_dir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  scratch_dir(const scratch_dir&) = delete;
  scratch_dir& operator=(const scratch_dir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

private:
  fs::path path_;
};

std::string demangle(const std::string& name) {
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> d(
      abi::__cxa_demangle(name.c_str(), nullptr, nullptr, &status), std::free);
  return status == 0 && d ? std::string(d.get()) : name;
}

std::string hex_bits(const scalar_spec& spec, std::int64_t raw) {
  return fmt::format("{:0{}x}", storage_of(spec, raw), storage_bits(spec) / 4);
}

/// Compares one line the target printed with the host's answer; empty when they agree.
std::string compare(const scalar_spec& spec, const step_case& c, std::size_t index,
                    const std::string& line) {
  std::istringstream in(line);
  std::string word;
  std::size_t got_index = 0;
  int status = -1;
  int sweeps = -1;
  in >> word >> got_index >> word >> status >> word >> sweeps >> word;
  if (!in || got_index != index || word != "dU")
    return fmt::format("case {}: the target printed '{}'", index, line);
  const auto expect = [&](const char* what, const std::vector<std::int64_t>& host) -> std::string {
    for (std::size_t i = 0; i < host.size(); ++i) {
      std::string bits;
      in >> bits;
      if (bits != hex_bits(spec, host[i]))
        return fmt::format("case {} ({}): {}[{}] is {} on the target, {} on the host", index,
                           c.name, what, i, bits, hex_bits(spec, host[i]));
    }
    return {};
  };
  if (std::string m = expect("dU", c.dU); !m.empty()) return m;
  in >> word;
  if (word != "lambda") return fmt::format("case {}: the target printed '{}'", index, line);
  if (std::string m = expect("lambda", c.lambda); !m.empty()) return m;
  if (sweeps != c.sweeps)
    return fmt::format("case {} ({}): {} sweeps on the target, {} on the host", index, c.name,
                       sweeps, c.sweeps);
  return {};
}

struct elf_symbol {
  std::uint64_t size = 0;
  char type = '?';
};

/// Defined symbols with their sizes, by demangled name.
std::map<std::string, elf_symbol> symbols(const toolchain& tools, const fs::path& elf) {
  const process_result r = run_process({tools.nm, "-S", "-C", "--defined-only", elf.string()});
  if (r.exit_code != 0) throw toolchain_error(tools.nm + " failed: " + first_line(r.output));
  std::map<std::string, elf_symbol> out;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) {
    std::istringstream f(line);
    std::string addr, size, type;
    if (!(f >> addr >> size) || size.size() == 1) continue; // a symbol without a size
    if (!(f >> type) || type.size() != 1) continue;
    std::string name;
    std::getline(f >> std::ws, name);
    out[name] = {std::stoull(size, nullptr, 16), type[0]};
  }
  return out;
}

footprint size_of(const toolchain& tools, const fs::path& elf,
                  const std::vector<case_cost>& cases) {
  const auto syms = symbols(tools, elf);
  footprint f;
  for (const case_cost& c : cases)
    for (const auto& [fn, n] : c.functions)
      if (const auto it = syms.find(fn); it != syms.end()) f.code_by_function[fn] = it->second.size;
  for (const auto& [fn, bytes] : f.code_by_function) f.code_bytes += bytes;
  for (const auto& [name, s] : syms) {
    for (const char* heap : {"malloc", "free", "_sbrk", "_malloc_r", "operator new"})
      if (name.rfind(heap, 0) == 0) f.heap_symbols.push_back(name);
    if (name.rfind("qmpc_controller::data::", 0) == 0) f.data_bytes += s.size;
    if (name == "(anonymous namespace)::mpc") f.workspace_bytes += s.size;
  }
  return f;
}

/// The step's object, compiled with the target's flags and qmpc's base flags.
std::vector<std::string> compile_command(const toolchain& tools, const target_spec& t,
                                         const fs::path& dir,
                                         const std::vector<std::string>& extra) {
  std::vector<std::string> cmd = {tools.cxx};
  cmd.insert(cmd.end(), t.flags.begin(), t.flags.end());
  for (const char* f :
       {"-std=c++20", "-O2", "-fno-exceptions", "-fno-rtti", "-fno-threadsafe-statics",
        "-ffunction-sections", "-fdata-sections", "-ffp-contract=off"})
    cmd.emplace_back(f);
  cmd.insert(cmd.end(), extra.begin(), extra.end());
  cmd.insert(cmd.end(),
             {"-I" + dir.string(), "-I" + (dir / "include").string(), "-I" + tools.target_dir, "-c",
              (dir / "measure_main.cpp").string(), "-o", (dir / "step.o").string()});
  return cmd;
}

/// Linked by the C driver: the step needs no libstdc++ (Debian ships its headers only).
std::vector<std::string> link_command(const toolchain& tools, const target_spec& t,
                                      const fs::path& dir) {
  std::vector<std::string> cmd = {tools.cc};
  cmd.insert(cmd.end(), t.flags.begin(), t.flags.end());
  const fs::path rt = fs::path(tools.target_dir) / t.name;
  cmd.insert(cmd.end(), {"-nostartfiles", "--specs=nano.specs", (dir / "step.o").string(),
                         (rt / "libqmpc_rt.a").string(), "-T", (rt / "qmpc_rt.ld").string(),
                         "-Wl,--gc-sections", "-lc", "-lgcc", "-o", (dir / "step.elf").string()});
  return cmd;
}

std::vector<case_cost> read_counts(const fs::path& file, const std::vector<step_case>& cases,
                                   const target_spec& t) {
  std::ifstream in(file);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("intervals"))
    throw toolchain_error(file.string() + ": the QEMU plugin wrote no counts");
  const auto& iv = j.at("intervals");
  if (iv.size() != cases.size())
    throw toolchain_error(
        fmt::format("the QEMU plugin saw {} measured steps, expected {}", iv.size(), cases.size()));
  std::vector<case_cost> out;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    case_cost c;
    c.host = cases[i];
    c.instructions = iv[i].at("instructions").get<std::uint64_t>();
    for (const auto& [m, n] : iv[i].at("mnemonics").items())
      c.mnemonics[m] = n.get<std::uint64_t>();
    for (const auto& [f, n] : iv[i].at("functions").items())
      c.functions[demangle(f)] += n.get<std::uint64_t>();
    c.classes = by_class(c.mnemonics);
    c.modelled_cycles = modelled_cycles(t.core, c.mnemonics);
    out.push_back(std::move(c));
  }
  return out;
}

} // namespace

const std::vector<target_spec>& targets() {
  static const std::vector<target_spec> all = {
      {"cortex-m0plus",
       {"-mcpu=cortex-m0plus", "-mthumb", "-mfloat-abi=soft"},
       "mps2-an385",
       core_model::m0plus,
       false,
       false,
       48},
      {"cortex-m3",
       {"-mcpu=cortex-m3", "-mthumb", "-mfloat-abi=soft"},
       "mps2-an385",
       core_model::m3,
       false,
       false,
       72},
      {"cortex-m4f",
       {"-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"},
       "mps2-an386",
       core_model::m4,
       true,
       false,
       168},
      {"cortex-m7",
       {"-mcpu=cortex-m7", "-mthumb", "-mfpu=fpv5-d16", "-mfloat-abi=hard"},
       "mps2-an500",
       core_model::m7,
       true,
       true,
       216},
  };
  return all;
}

std::string target_names() {
  std::string names;
  for (const target_spec& t : targets()) names += (names.empty() ? "" : ", ") + t.name;
  return names;
}

std::string typical_clocks() {
  std::string s;
  for (const target_spec& t : targets())
    s += fmt::format("{}{} {:g} MHz", s.empty() ? "" : ", ", t.name, t.typical_clock_mhz);
  return s;
}

double clock_mhz_of(const target_spec& target, std::optional<double> asked) {
  const double clock = asked.value_or(target.typical_clock_mhz);
  if (!(clock > 0))
    throw std::invalid_argument("--clock-mhz: expected a clock above 0 MHz, found " +
                                fmt::format("{:g}", clock));
  return clock;
}

const target_spec& find_target(const std::string& name) {
  for (const target_spec& t : targets())
    if (t.name == name) return t;
  throw std::invalid_argument("one of " + target_names());
}

toolchain find_toolchain() {
  toolchain t;
  t.cxx = on_path("arm-none-eabi-g++");
  t.cc = on_path("arm-none-eabi-gcc");
  t.nm = on_path("arm-none-eabi-nm");
  t.qemu = on_path("qemu-system-arm");
  std::string missing;
  if (t.cxx.empty()) missing += " arm-none-eabi-g++";
  if (t.cc.empty()) missing += " arm-none-eabi-gcc";
  if (t.nm.empty()) missing += " arm-none-eabi-nm";
  if (t.qemu.empty()) missing += " qemu-system-arm";
  if (!missing.empty()) throw toolchain_error("not found on PATH:" + missing + "; " + install_hint);
  t.target_dir = find_target_dir();
  t.cxx_version = first_line(run_process({t.cxx, "--version"}).output);
  t.qemu_version = first_line(run_process({t.qemu, "--version"}).output);
  return t;
}

std::vector<step_case> recorded_cases(const scenario& sc, const scalar_spec& spec) {
  const controller_offline off = prepare_controller(sc.problem);
  const auto runner = verify::make_runner(spec, off, {false, false});
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  runner->start(matrix_cast<reference>(setup.xm_prev), matrix_cast<reference>(setup.u_prev),
                matrix_cast<reference>(setup.reference));
  std::vector<step_case> all;
  verify::step_record rec;
  run_plant_loop<reference>(
      sc.problem, setup,
      [&](int k, const vector<reference>& xm, const vector<reference>&, const vector<reference>&) {
        const verify::controller_image before = runner->image();
        runner->step(xm, rec);
        const verify::controller_image after = runner->image();
        const auto applied = static_cast<std::ptrdiff_t>(after.dims.p);
        all.push_back({"", k, to_string(rec.status), rec.sweeps, rec.computed_sweeps,
                       before.xm_prev, before.u_prev, before.lambda, after.xm, before.r,
                       std::vector<std::int64_t>(after.dU.begin(), after.dU.begin() + applied),
                       after.lambda});
        return rec.u;
      });
  // the first unconstrained step, the first constrained one, and the first with the most sweeps
  // that the target's step computes (in a Q format it computes none after a sweep that changed
  // no multiplier: the budget's last sweeps are then not the most work)
  std::vector<std::pair<std::string, std::size_t>> picks;
  const auto first = [&](auto&& pred) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < all.size(); ++i)
      if (pred(all[i])) return i;
    return std::nullopt;
  };
  if (auto i = first([](const step_case& c) { return c.status == "unconstrained_optimal"; }))
    picks.emplace_back("unconstrained", *i);
  if (auto i = first([](const step_case& c) { return c.status != "unconstrained_optimal"; }))
    picks.emplace_back("constrained", *i);
  int most = -1;
  for (const step_case& c : all) most = std::max(most, c.computed_sweeps);
  if (most > 0)
    if (auto i = first([&](const step_case& c) { return c.computed_sweeps == most; }))
      picks.emplace_back("most sweeps", *i);
  std::vector<step_case> out;
  for (const auto& pick : picks) {
    const step_case& chosen = all[pick.second];
    const auto same = std::find_if(out.begin(), out.end(),
                                   [&](const step_case& c) { return c.step == chosen.step; });
    if (same != out.end()) {
      same->name += ", " + pick.first;
      continue;
    }
    out.push_back(chosen);
    out.back().name = pick.first;
  }
  return out;
}

measurement measure_step(const scenario& sc_in, const scalar_spec& spec, const target_spec& t,
                         const toolchain& tools, const measure_options& options) {
  const auto start = std::chrono::steady_clock::now();
  scenario sc = sc_in;
  if (options.max_sweeps) sc.problem.solver.max_sweeps = *options.max_sweeps;
  if (options.warm_start) sc.problem.options.warm_start = *options.warm_start;
  const std::vector<step_case> cases = recorded_cases(sc, spec);
  if (cases.empty()) throw toolchain_error(sc.file + ": the closed loop has no step to measure");

  const scratch_dir dir;
  for (const export_file& f : export_controller(sc, spec))
    write_file(dir.path() / f.path, f.content);
  write_file(dir.path() / "qmpc_measure_cases.hpp", cases_header(spec, cases));
  write_file(dir.path() / "measure_main.cpp", measure_main_source());

  for (const auto& command : {compile_command(tools, t, dir.path(), options.extra_flags),
                              link_command(tools, t, dir.path())}) {
    const process_result built = run_process(command);
    // a stop (SIGINT, SIGTERM) reaches the compiler too: say the stop, not its failure
    verify::throw_if_cancelled();
    if (built.exit_code != 0)
      throw toolchain_error(
          fmt::format("{} for {} failed: {}", command.front(), t.name, first_line(built.output)));
  }
  const fs::path counts = dir.path() / "counts.json";
  const process_result ran = run_process(
      {tools.qemu, "-M", t.machine, "-nographic", "-monitor", "none", "-serial", "none",
       "-semihosting", "-kernel", (dir.path() / "step.elf").string(), "-plugin",
       (fs::path(tools.target_dir) / "qmpc_qemu_count.so").string() + ",out=" + counts.string()},
      120);
  verify::throw_if_cancelled();
  if (ran.exit_code != 0 || ran.output.find("done\n") == std::string::npos)
    throw toolchain_error(fmt::format("the step on {} ({}) did not finish: exit {}, '{}'", t.name,
                                      t.machine, ran.exit_code, first_line(ran.output)));
  measurement m;
  m.target = t.name;
  m.representation = spec.canonical_name();
  m.cases = read_counts(counts, cases, t);
  std::istringstream lines(ran.output);
  std::size_t index = 0;
  m.bits_match = true;
  for (std::string line; std::getline(lines, line) && index < m.cases.size();) {
    if (line.rfind("case ", 0) != 0) continue;
    case_cost& c = m.cases[index];
    c.mismatch = compare(spec, c.host, index, line);
    c.bits_match = c.mismatch.empty();
    m.bits_match = m.bits_match && c.bits_match;
    ++index;
  }
  if (index != m.cases.size()) {
    m.bits_match = false;
    for (std::size_t i = index; i < m.cases.size(); ++i)
      m.cases[i].mismatch = fmt::format("case {}: the target printed no answer", i);
  }
  m.size = size_of(tools, dir.path() / "step.elf", m.cases);
  m.compiler = tools.cxx_version;
  m.qemu = tools.qemu_version;
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return m;
}

void measure_remedies(const scenario& sc, std::vector<verify::remedy_result>& results,
                      const scalar_spec& spec, const target_spec& target, const toolchain& tools,
                      int threads, std::optional<double> clock_mhz) {
  const double clock = clock_mhz_of(target, clock_mhz);
  verify::parallel_for(results.size(), threads, [&](std::size_t i) {
    verify::remedy_result& r = results[i];
    const measurement m = measure_step(verify::with_remedy(sc, r.setting), spec, target, tools);
    const case_cost& most = m.cases.back(); // the loop's step with the most sweeps
    r.cost = verify::remedy_cost{target.name,
                                 spec.canonical_name(),
                                 most.instructions,
                                 most.modelled_cycles,
                                 clock,
                                 modelled_us(most.modelled_cycles, clock),
                                 m.bits_match};
  });
  verify::throw_if_cancelled(); // a stop during the last measurement writes nothing
}

} // namespace qmpc::target
