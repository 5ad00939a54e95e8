// `qmpc gate`: metrics from the engine, the baseline document, the config, and the comparison.
// The outputs (text, Markdown, JUnit, JSON) are in gate_output.cpp.

#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/reports/gate.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/verify/work.hpp>

#include <fmt/format.h>

#include <sys/utsname.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <set>

#ifndef QMPC_VERSION
#error "QMPC_VERSION is set by the build"
#endif
#ifndef QMPC_BUILD_FLAGS
#error "QMPC_BUILD_FLAGS is set by the build"
#endif
#ifndef QMPC_FP_CONTRACT_MODE
#error "QMPC_FP_CONTRACT_MODE is set by the build"
#endif

namespace qmpc::reports::gate {

using json = nlohmann::json;

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

const std::vector<metric_info> all_metrics = {
    {"verdict", metric_kind::verdict, better::lower,
     "the engine's verdict: 0 pass, 1 warn, 2 fail"},
    {"data_fits", metric_kind::fits, better::higher,
     "1 when the format holds the controller's offline data, 0 when it cannot run at all"},
    {"u_divergence_max", metric_kind::divergence, better::lower,
     "worst divergence of the applied u from the 50-digit loop, as a fraction of the u range"},
    {"u_divergence_p99", metric_kind::divergence, better::lower,
     "99th percentile over the steps of the same divergence"},
    {"u_divergence_bits", metric_kind::bits, better::higher,
     "bits of agreement of the applied u with the 50-digit loop at the scale of the u range"},
    {"y_divergence_max", metric_kind::divergence, better::lower,
     "worst divergence of the output y from the 50-digit loop, as a fraction of its span"},
    {"du_violation_max", metric_kind::violation, better::lower,
     "worst rate-limit violation of an applied move, as a fraction of the limit"},
    {"u_violation_max", metric_kind::violation, better::lower,
     "worst input-limit violation of an applied input, as a fraction of the limit"},
    {"budget_hit_rate", metric_kind::rate, better::lower,
     "fraction of steps on which the sweep budget ran out"},
    {"sweeps_p50", metric_kind::sweeps, better::lower, "median sweeps per step"},
    {"sweeps_p90", metric_kind::sweeps, better::lower, "90th percentile of sweeps per step"},
    {"sweeps_max", metric_kind::sweeps, better::lower, "most sweeps on a step"},
    {"kkt_stationarity", metric_kind::kkt, better::lower,
     "worst stationarity residual on the exact QP"},
    {"kkt_primal", metric_kind::kkt, better::lower, "worst primal violation on the exact QP"},
    {"kkt_dual", metric_kind::kkt, better::lower, "worst dual violation on the exact QP"},
    {"kkt_complementarity", metric_kind::kkt, better::lower,
     "worst complementarity residual on the exact QP"},
    {"distance_to_optimum_max", metric_kind::kkt, better::lower,
     "worst distance of dU from the exact optimum (infinity norm)"},
    {"events_saturations", metric_kind::events, better::lower, "fixed-point saturations"},
    {"events_wraps", metric_kind::events, better::lower, "fixed-point wraps"},
    {"events_divisions_by_zero", metric_kind::events, better::lower,
     "fixed-point divisions by zero"},
    {"events_invalid", metric_kind::events, better::lower,
     "invalid fixed-point operations (NaN converted, square root of a negative number)"},
    {"events_checked_overflows", metric_kind::events, better::lower,
     "overflows under the checked policy"},
    {"headroom_bits_min", metric_kind::headroom, better::higher,
     "least range headroom over the solver's named quantities, in bits"},
    {"mc_verdict_worst", metric_kind::verdict, better::lower,
     "Monte Carlo: the worst verdict over the samples"},
    {"mc_fail_samples", metric_kind::count, better::lower,
     "Monte Carlo: samples with a fail verdict"},
    {"mc_u_divergence_max", metric_kind::divergence, better::lower,
     "Monte Carlo: the worst u divergence over the samples"},
    {"mc_du_violation_max", metric_kind::violation, better::lower,
     "Monte Carlo: the worst rate-limit violation over the samples"},
    {"mc_u_violation_max", metric_kind::violation, better::lower,
     "Monte Carlo: the worst input-limit violation over the samples"},
    {"mc_budget_hit_rate", metric_kind::rate, better::lower,
     "Monte Carlo: fraction of all steps of all samples on which the budget ran out"},
    {"mc_sweeps_max", metric_kind::sweeps, better::lower,
     "Monte Carlo: most sweeps on a step of any sample"},
    {"target_instructions_max", metric_kind::cost, better::lower,
     "with a target: instructions of the costliest measured step (exact, from QEMU)"},
    {"target_cycles_max", metric_kind::cost, better::lower,
     "with a target: modelled cycles of the costliest measured step (a model)"},
    {"target_code_bytes", metric_kind::cost, better::lower,
     "with a target: code of the functions the measured steps ran"},
    {"target_data_bytes", metric_kind::cost, better::lower,
     "with a target: the offline data in flash"},
    {"target_bits_match", metric_kind::fits, better::higher,
     "with a target: 1 when the target computes the host's dU and lambda bit for bit"},
};

const std::vector<std::pair<metric_kind, std::string_view>> kind_names = {
    {metric_kind::verdict, "verdict"},       {metric_kind::fits, "fits"},
    {metric_kind::divergence, "divergence"}, {metric_kind::bits, "bits"},
    {metric_kind::violation, "violation"},   {metric_kind::rate, "rate"},
    {metric_kind::sweeps, "sweeps"},         {metric_kind::kkt, "kkt"},
    {metric_kind::events, "events"},         {metric_kind::headroom, "headroom"},
    {metric_kind::count, "count"},           {metric_kind::cost, "cost"}};

[[noreturn]] void fail(const std::string& file, const std::string& field,
                       const std::string& expected) {
  throw gate_error(file + ": " + field + ": expected " + expected);
}

std::optional<double> decode(const json& v) {
  if (v.is_number()) return v.get<double>();
  if (v == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (v == "inf") return inf;
  if (v == "-inf") return -inf;
  return std::nullopt;
}

/// Worse-is-larger view of a value: NaN is the worst there is.
double badness(double v, better dir) {
  if (std::isnan(v)) return inf;
  return dir == better::lower ? v : -v;
}

std::string show(double v) { return show_value(v); }

std::string show_tolerance(const tolerance& t) {
  if (t.absolute == 0 && t.relative == 0) return "none";
  if (t.relative == 0) return show(t.absolute);
  if (t.absolute == 0) return fmt::format("{:g}%", 100 * t.relative);
  return fmt::format("{:g}% or {}", 100 * t.relative, show(t.absolute));
}

bool matches(const std::string& pattern, const std::string& value) {
  return pattern.empty() || pattern == "*" || pattern == value;
}

/// A metric's own name matches only that metric ("verdict" is not also mc_verdict_worst); a
/// kind's name matches every metric of the kind.
bool metric_matches(const std::string& pattern, const metric_info& m) {
  if (pattern.empty() || pattern == "*") return true;
  if (find_metric(pattern) != nullptr) return pattern == m.name;
  return pattern == to_string(m.kind);
}

std::string scenario_id(const std::string& file) {
  return std::filesystem::path(file).stem().string();
}

// ---- config ----------------------------------------------------------------------------------

/// Checks that `obj` is an object with no keys but `allowed`.
void only_keys(const json& obj, const std::string& file, const std::string& field,
               const std::set<std::string>& allowed) {
  if (!obj.is_object()) fail(file, field.empty() ? "(document)" : field, "an object");
  for (const auto& item : obj.items())
    if (allowed.count(item.key()) == 0) {
      std::string keys;
      for (const auto& k : allowed) keys += (keys.empty() ? "" : ", ") + k;
      fail(file, (field.empty() ? "" : field + ".") + item.key(),
           "one of the keys " + keys + " (a misspelt key would loosen the gate unseen)");
    }
}

double number_at(const json& obj, const std::string& key, const std::string& file,
                 const std::string& field, double lo) {
  const json& v = obj.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo)
    fail(file, field + "." + key, fmt::format("a number of at least {:g}", lo));
  return v.get<double>();
}

std::string string_at(const json& obj, const std::string& key, const std::string& file,
                      const std::string& field) {
  if (!obj.contains(key)) return "";
  if (!obj.at(key).is_string()) fail(file, field + "." + key, "a string");
  return obj.at(key).get<std::string>();
}

void check_metric_pattern(const std::string& pattern, const std::string& file,
                          const std::string& field, bool kinds_too) {
  if (pattern.empty() || pattern == "*" || find_metric(pattern) != nullptr) return;
  if (kinds_too && kind_named(pattern)) return;
  std::string names;
  for (const auto& m : metrics()) names += (names.empty() ? "" : ", ") + std::string(m.name);
  if (kinds_too)
    for (const auto& k : kind_names) names += ", " + std::string(k.second);
  fail(file, field,
       "a metric" + std::string(kinds_too ? " or a kind of metric" : "") + " (" + names +
           "), found '" + printable(pattern) + "'");
}

} // namespace

json encode_value(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

std::string show_value(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::fabs(v) < 1e9) return fmt::format("{:.0f}", v);
  return fmt::format("{:.3g}", v);
}

const std::vector<metric_info>& metrics() { return all_metrics; }

const metric_info* find_metric(std::string_view name) {
  for (const auto& m : all_metrics)
    if (m.name == name) return &m;
  return nullptr;
}

std::string_view to_string(metric_kind k) {
  for (const auto& [kind, name] : kind_names)
    if (kind == k) return name;
  return "?";
}

std::optional<metric_kind> kind_named(std::string_view name) {
  for (const auto& [kind, n] : kind_names)
    if (n == name) return kind;
  return std::nullopt;
}

family family_of(const std::string& scalar) {
  const scalar_spec s = parse_scalar_name(scalar);
  if (s.kind == scalar_spec::family::fixed) return family::fixed_point;
  if (scalar == "f32") return family::single_precision;
  if (scalar == "f16" || scalar == "bf16") return family::half_precision;
  return family::double_precision; // f64, mp50
}

std::string_view to_string(family f) {
  switch (f) {
  case family::double_precision: return "double";
  case family::single_precision: return "single";
  case family::half_precision: return "half";
  case family::fixed_point: return "fixed";
  }
  return "?";
}

double tolerance::allowed(double baseline) const {
  const double rel = std::isfinite(baseline) ? relative * std::fabs(baseline) : 0.0;
  return std::max(absolute, rel);
}

tolerance default_tolerance(metric_kind kind, family f) {
  // the smallest change that is more than the arithmetic's own noise, per family
  const auto per_family = [f](double dbl, double sgl, double half, double fixed) {
    switch (f) {
    case family::double_precision: return dbl;
    case family::single_precision: return sgl;
    case family::half_precision: return half;
    case family::fixed_point: return fixed;
    }
    return dbl;
  };
  switch (kind) {
  case metric_kind::verdict:
  case metric_kind::fits:
  case metric_kind::count: return {0, 0};
  case metric_kind::divergence:
  case metric_kind::kkt: return {per_family(1e-12, 1e-6, 1e-3, 1e-6), 0.10};
  case metric_kind::bits: return {0.5, 0};
  case metric_kind::violation: return {per_family(1e-9, 1e-4, 1e-2, 1e-4), 0.10};
  case metric_kind::rate: return {0.005, 0};
  case metric_kind::sweeps: return {1, 0.05};
  case metric_kind::events: return {0, 0.05};
  case metric_kind::headroom: return {0.5, 0};
  case metric_kind::cost: return {0, 0.03}; // counts move by a few instructions with the code
  }
  return {0, 0};
}

config parse_config(const std::string& text, const std::string& file) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) { // a syntax error, or a number beyond double's range
    fail(file, "(document)", std::string("a JSON gate config (") + e.what() + ")");
  }
  if (const auto repeated = repeated_json_key(text)) fail(file, *repeated, repeated_key_expected);
  only_keys(doc, file, "",
            {"qmpc_gate", "scalars", "steps", "monte_carlo", "perturb", "tolerances",
             "requirements", "target", "allow_missing", "allow_new"});
  if (!doc.contains("qmpc_gate") || doc.at("qmpc_gate") != config_schema_version)
    fail(file, "qmpc_gate", fmt::format("{} (the version of the config)", config_schema_version));
  config c;
  if (doc.contains("scalars")) {
    const json& s = doc.at("scalars");
    if (!s.is_array() || s.empty()) fail(file, "scalars", "a non-empty array of representations");
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!s[i].is_string()) fail(file, fmt::format("scalars[{}]", i), "a string");
      try {
        (void)parse_representation(s[i].get<std::string>());
      } catch (const std::exception& e) {
        fail(file, fmt::format("scalars[{}]", i), e.what());
      }
      c.scalars.push_back(s[i].get<std::string>());
    }
  }
  if (doc.contains("target")) {
    const json& t = doc.at("target");
    const std::string names = target::target_names();
    if (!t.is_string()) fail(file, "target", "one of " + names);
    try {
      c.target = target::find_target(t.get<std::string>()).name;
    } catch (const std::invalid_argument&) {
      fail(file, "target", "one of " + names);
    }
  }
  if (doc.contains("steps")) {
    const json& s = doc.at("steps");
    if (!s.is_number_integer() || s.get<long long>() < 0 || s.get<long long>() > 1000000)
      fail(file, "steps", "an integer from 0 to 1000000");
    c.steps = s.get<int>();
  }
  if (doc.contains("monte_carlo")) {
    const json& mc = doc.at("monte_carlo");
    only_keys(mc, file, "monte_carlo", {"samples", "seed"});
    if (!mc.contains("samples") || !mc.at("samples").is_number_integer() ||
        mc.at("samples").get<long long>() < 0 || mc.at("samples").get<long long>() > 100000)
      fail(file, "monte_carlo.samples", "an integer from 0 to 100000");
    c.monte_carlo = mc.at("samples").get<int>();
    if (mc.contains("seed")) {
      if (!mc.at("seed").is_number_unsigned())
        fail(file, "monte_carlo.seed", "an integer from 0 to 18446744073709551615");
      c.seed = mc.at("seed").get<std::uint64_t>();
    }
  }
  if (doc.contains("perturb")) {
    const json& p = doc.at("perturb");
    only_keys(p, file, "perturb", {"matrix", "row", "col", "factor"});
    verify::offline_perturbation q;
    q.matrix = string_at(p, "matrix", file, "perturb");
    const auto& names = verify::offline_matrix_names();
    if (std::find(names.begin(), names.end(), q.matrix) == names.end()) {
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
      fail(file, "perturb.matrix", "one of " + all);
    }
    for (const char* key : {"row", "col"}) {
      if (!p.contains(key) || !p.at(key).is_number_integer() || p.at(key).get<long long>() < 1 ||
          p.at(key).get<long long>() > 100000)
        fail(file, std::string("perturb.") + key, "an integer from 1 (the first) to 100000");
      (std::string(key) == "row" ? q.row : q.col) = p.at(key).get<int>();
    }
    if (!p.contains("factor")) fail(file, "perturb.factor", "a number");
    q.factor = number_at(p, "factor", file, "perturb", -inf);
    c.perturb = q;
  }
  if (doc.contains("tolerances")) {
    const json& list = doc.at("tolerances");
    if (!list.is_array()) fail(file, "tolerances", "an array of tolerance rules");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = fmt::format("tolerances[{}]", i);
      only_keys(list[i], file, at,
                {"scenario", "representation", "metric", "absolute", "relative"});
      tolerance_rule r;
      r.scenario = string_at(list[i], "scenario", file, at);
      r.representation = string_at(list[i], "representation", file, at);
      r.metric = string_at(list[i], "metric", file, at);
      check_metric_pattern(r.metric, file, at + ".metric", true);
      if (list[i].contains("absolute")) r.absolute = number_at(list[i], "absolute", file, at, 0);
      if (list[i].contains("relative")) r.relative = number_at(list[i], "relative", file, at, 0);
      if (!r.absolute && !r.relative) fail(file, at, "an absolute or a relative tolerance");
      c.tolerances.push_back(r);
    }
  }
  if (doc.contains("requirements")) {
    const json& list = doc.at("requirements");
    if (!list.is_array()) fail(file, "requirements", "an array of requirements");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = fmt::format("requirements[{}]", i);
      only_keys(list[i], file, at, {"scenario", "representation", "metric", "at_most", "at_least"});
      requirement r;
      r.scenario = string_at(list[i], "scenario", file, at);
      r.representation = string_at(list[i], "representation", file, at);
      r.metric = string_at(list[i], "metric", file, at);
      if (r.metric.empty() || r.metric == "*") fail(file, at + ".metric", "a metric name");
      check_metric_pattern(r.metric, file, at + ".metric", false);
      if (list[i].contains("at_most")) r.at_most = number_at(list[i], "at_most", file, at, -inf);
      if (list[i].contains("at_least")) r.at_least = number_at(list[i], "at_least", file, at, -inf);
      if (!r.at_most && !r.at_least) fail(file, at, "at_most or at_least");
      c.requirements.push_back(r);
    }
  }
  for (const char* key : {"allow_missing", "allow_new"}) {
    if (!doc.contains(key)) continue;
    if (!doc.at(key).is_boolean()) fail(file, key, "true or false");
    (std::string(key) == "allow_missing" ? c.allow_missing : c.allow_new) = doc.at(key).get<bool>();
  }
  return c;
}

representation_spec parse_representation(const std::string& text) {
  representation_spec r;
  const auto eq = text.find('=');
  r.scalar = eq == std::string::npos ? text : text.substr(eq + 1);
  r.label = eq == std::string::npos ? text : text.substr(0, eq);
  if (r.label.empty())
    throw scalar_name_error("'" + printable(text) + "': expected LABEL=SCALAR with a label");
  (void)parse_scalar_name(r.scalar);
  return r;
}

environment this_environment() {
  environment e;
  e.qmpc = QMPC_VERSION;
#if defined(__clang__)
  e.compiler =
      fmt::format("clang {}.{}.{}", __clang_major__, __clang_minor__, __clang_patchlevel__);
#elif defined(__GNUC__)
  e.compiler = fmt::format("gcc {}.{}.{}", __GNUC__, __GNUC_MINOR__, __GNUC_PATCHLEVEL__);
#else
  e.compiler = "unknown";
#endif
  e.flags = QMPC_BUILD_FLAGS;
  e.fp_contract = QMPC_FP_CONTRACT_MODE;
  struct utsname u {};
  e.host = ::uname(&u) == 0 ? std::string(u.sysname) + " " + u.machine : "unknown";
  return e;
}

std::map<std::string, double> metrics_of(const verify::representation_check& r,
                                         const std::vector<verify::representation_check>& samples) {
  std::map<std::string, double> m;
  m["verdict"] = static_cast<double>(r.result);
  m["data_fits"] = r.unfit ? 0 : 1;
  if (!r.unfit) {
    m["u_divergence_max"] = r.loop_u.relative;
    m["u_divergence_p99"] = r.loop_u.p99_relative;
    m["u_divergence_bits"] = r.loop_u.bits;
    m["y_divergence_max"] = r.loop_y.relative;
    m["du_violation_max"] = r.worst_du.fraction;
    m["u_violation_max"] = r.worst_u.fraction;
    m["budget_hit_rate"] =
        r.steps > 0 ? static_cast<double>(r.budget_hits) / static_cast<double>(r.steps) : 0.0;
    m["sweeps_p50"] = r.sweeps.p50;
    m["sweeps_p90"] = r.sweeps.p90;
    m["sweeps_max"] = r.sweeps.max;
    m["kkt_stationarity"] = r.worst_kkt.stationarity;
    m["kkt_primal"] = r.worst_kkt.primal_violation;
    m["kkt_dual"] = r.worst_kkt.dual_violation;
    m["kkt_complementarity"] = r.worst_kkt.complementarity;
    m["distance_to_optimum_max"] = r.worst_distance_to_optimum;
    m["events_saturations"] = static_cast<double>(r.events.saturations);
    m["events_wraps"] = static_cast<double>(r.events.wraps);
    m["events_divisions_by_zero"] = static_cast<double>(r.events.divisions_by_zero);
    m["events_invalid"] = static_cast<double>(r.events.invalid);
    m["events_checked_overflows"] = static_cast<double>(r.events.checked_overflows);
    double headroom = inf;
    for (const auto& q : r.ranges) headroom = std::min(headroom, q.headroom_bits);
    m["headroom_bits_min"] = headroom;
    if (r.non_finite) // an input that is not finite: no measured number means anything
      for (const char* k :
           {"u_divergence_max", "u_divergence_p99", "u_divergence_bits", "y_divergence_max",
            "du_violation_max", "u_violation_max", "kkt_stationarity", "kkt_primal", "kkt_dual",
            "kkt_complementarity", "distance_to_optimum_max"})
        m[k] = std::numeric_limits<double>::quiet_NaN();
  }
  if (!samples.empty()) {
    double worst = 0, fails = 0, div = 0, du = 0, u = 0, sweeps = 0;
    double hits = 0, steps = 0;
    for (const auto& s : samples) {
      worst = std::max(worst, static_cast<double>(s.result));
      if (s.result == verify::verdict::fail) ++fails;
      if (s.unfit) continue;
      // a sample that is not finite makes the worst case NaN: the worst there is
      const auto worst_of = [](double acc, double v) {
        return std::isnan(v) ? v : std::max(acc, v);
      };
      const double nan = std::numeric_limits<double>::quiet_NaN();
      div = worst_of(div, s.non_finite ? nan : s.loop_u.relative);
      du = worst_of(du, s.non_finite ? nan : s.worst_du.fraction);
      u = worst_of(u, s.non_finite ? nan : s.worst_u.fraction);
      sweeps = std::max(sweeps, s.sweeps.max);
      hits += s.budget_hits;
      steps += s.steps;
    }
    m["mc_verdict_worst"] = worst;
    m["mc_fail_samples"] = fails;
    if (!r.unfit) {
      m["mc_u_divergence_max"] = div;
      m["mc_du_violation_max"] = du;
      m["mc_u_violation_max"] = u;
      m["mc_budget_hit_rate"] = steps > 0 ? hits / steps : 0.0;
      m["mc_sweeps_max"] = sweeps;
    }
  }
  return m;
}

namespace {

/// The step measured on the target, for a representation a target runs and whose data fit (the
/// others have no target metrics, and a note says why).
void add_target_metrics(measured_scenario& ms, const scenario& sc,
                        const verify::representation_check& r, const std::string& target_name,
                        const target::toolchain& tools) {
  measured_representation& mr = ms.representations.back();
  const scalar_spec spec = parse_scalar_name(mr.scalar);
  try {
    (void)target::target_type(spec);
  } catch (const target::export_error& e) {
    ms.notes.push_back(
        fmt::format("target: {} in {} is not measured ({})", mr.label, ms.id, e.what()));
    return;
  }
  if (r.unfit) {
    ms.notes.push_back(
        fmt::format("target: {} in {} is not measured (its data do not fit)", mr.label, ms.id));
    return;
  }
  const target::measurement t =
      target::measure_step(sc, spec, target::find_target(target_name), tools);
  double instructions = 0;
  double cycles = 0;
  for (const target::case_cost& c : t.cases) {
    instructions = std::max(instructions, static_cast<double>(c.instructions));
    cycles = std::max(cycles, c.modelled_cycles);
  }
  mr.metrics["target_instructions_max"] = instructions;
  mr.metrics["target_cycles_max"] = cycles;
  mr.metrics["target_code_bytes"] = static_cast<double>(t.size.code_bytes);
  mr.metrics["target_data_bytes"] = static_cast<double>(t.size.data_bytes);
  mr.metrics["target_bits_match"] = t.bits_match ? 1 : 0;
}

verify::check_settings settings_for(const config& cfg, std::vector<representation_spec>& specs) {
  const std::vector<std::string> names =
      cfg.scalars.empty() ? verify::check_settings{}.scalars : cfg.scalars;
  std::set<std::string> labels;
  verify::check_settings s;
  s.scalars.clear();
  s.steps = cfg.steps;
  s.perturb = cfg.perturb;
  for (const auto& n : names) {
    representation_spec r = parse_representation(n);
    if (!labels.insert(r.label).second)
      throw gate_error("--scalar: '" + printable(r.label) +
                       "': expected each label once (name a second one LABEL=SCALAR)");
    s.scalars.push_back(r.scalar);
    specs.push_back(std::move(r));
  }
  return s;
}

void check_ids(const std::vector<std::string>& files) {
  std::map<std::string, std::string> seen;
  for (const auto& f : files) {
    const auto [it, fresh] = seen.emplace(scenario_id(f), f);
    if (!fresh)
      throw gate_error(f +
                       ": (scenario): expected file names that differ without their "
                       "directory: the baseline knows a scenario by its file name, and " +
                       it->second + " has the same");
  }
}

} // namespace

verify::work_estimate estimate(const std::vector<std::string>& files, const config& cfg) {
  std::vector<representation_spec> specs;
  const verify::check_settings s = settings_for(cfg, specs);
  verify::work_estimate w;
  for (const auto& f : files) {
    const scenario sc = load_scenario(f);
    const verify::work_estimate one = verify::estimate_check(sc, s, s.scalars.size());
    w += one;
    if (cfg.monte_carlo > 0 && sc.envelope) {
      w.loops += static_cast<std::uint64_t>(cfg.monte_carlo) * one.loops;
      w.steps += static_cast<std::uint64_t>(cfg.monte_carlo) * one.steps;
      w.macs += cfg.monte_carlo * one.macs;
    }
  }
  return w;
}

measurement measure(const std::vector<std::string>& files, const config& cfg, int threads,
                    const std::function<void(std::size_t, std::size_t)>& progress) {
  check_ids(files);
  std::vector<representation_spec> specs;
  const verify::check_settings settings = settings_for(cfg, specs);
  measurement m;
  m.env = this_environment();
  m.settings = {{"steps", cfg.steps}, {"monte_carlo", cfg.monte_carlo}, {"seed", cfg.seed}};
  std::optional<target::toolchain> tools;
  if (!cfg.target.empty()) {
    m.settings["target"] = cfg.target;
    tools = target::find_toolchain(); // before any work: a missing tool is an input error
    m.settings["target_toolchain"] = tools->cxx_version + "; " + tools->qemu_version;
  }
  if (cfg.perturb)
    m.settings["perturb"] = {{"matrix", cfg.perturb->matrix},
                             {"row", cfg.perturb->row},
                             {"col", cfg.perturb->col},
                             {"factor", cfg.perturb->factor}};

  struct loaded {
    std::string file;
    scenario sc;
    json inputs;
  };
  std::vector<loaded> inputs;
  std::size_t total = 0;
  for (const auto& f : files) {
    const std::string text = read_scenario_text(f);
    loaded l{f, parse_scenario(text, f), json::parse(text)};
    const std::size_t samples =
        cfg.monte_carlo > 0 && l.sc.envelope ? static_cast<std::size_t>(cfg.monte_carlo) : 0;
    total += (1 + specs.size()) * (1 + samples);
    inputs.push_back(std::move(l));
  }
  std::size_t done = 0;
  std::mutex progress_mutex;
  const auto step = [&](std::size_t n) {
    std::lock_guard lock(progress_mutex);
    done += n;
    if (progress) progress(done, total);
  };

  // the nominal runs: several scenarios share the workers, one scenario its representations
  std::vector<verify::check_report> nominal(inputs.size());
  const bool across = inputs.size() > 1 && threads > 1;
  const auto nominal_run = [&](std::size_t i) {
    std::size_t seen = 0; // run_check counts from 0 for each scenario
    nominal[i] = verify::run_check(inputs[i].sc, settings, across ? 1 : threads,
                                   [&](std::size_t d, std::size_t) {
                                     step(d - seen);
                                     seen = d;
                                   });
  };
  if (across)
    verify::parallel_for(inputs.size(), threads, nominal_run);
  else
    for (std::size_t i = 0; i < inputs.size(); ++i) nominal_run(i);

  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const loaded& in = inputs[i];
    measured_scenario ms;
    ms.id = scenario_id(in.file);
    ms.file = in.file;
    ms.name = in.sc.name;
    ms.inputs = in.inputs;
    const verify::check_report& rep = nominal[i];
    std::vector<std::vector<verify::representation_check>> samples(specs.size());
    if (cfg.monte_carlo > 0 && !in.sc.envelope)
      ms.notes.push_back("monte_carlo: " + ms.id +
                         " has no envelope; its Monte-Carlo metrics are left out");
    if (cfg.monte_carlo > 0 && in.sc.envelope) {
      std::vector<verify::check_report> runs(static_cast<std::size_t>(cfg.monte_carlo));
      verify::parallel_for(runs.size(), threads, [&](std::size_t k) {
        runs[k] = verify::run_check(draw_from_envelope(in.sc, cfg.seed, k), settings, 1);
        step(1 + specs.size());
      });
      for (auto& run : runs)
        for (std::size_t r = 0; r < specs.size(); ++r) {
          run.representations[r].per_step.clear(); // what the metrics need is kept
          samples[r].push_back(std::move(run.representations[r]));
        }
    }
    for (std::size_t r = 0; r < specs.size(); ++r) {
      ms.representations.push_back(
          {specs[r].label, specs[r].scalar, metrics_of(rep.representations[r], samples[r])});
      if (tools) add_target_metrics(ms, in.sc, rep.representations[r], cfg.target, *tools);
    }
    m.scenarios.push_back(std::move(ms));
  }
  return m;
}

std::string baseline_text(const measurement& m) {
  json scenarios = json::object();
  for (const auto& s : m.scenarios) {
    json reps = json::object();
    for (const auto& r : s.representations) {
      json metrics = json::object();
      for (const auto& [name, v] : r.metrics) metrics[name] = encode_value(v);
      reps[r.label] = {{"scalar", r.scalar}, {"metrics", metrics}};
    }
    scenarios[s.id] = {{"file", std::filesystem::path(s.file).filename().string()},
                       {"name", s.name},
                       {"inputs", s.inputs},
                       {"representations", reps}};
  }
  const json doc = {{"schema", "qmpc-gate-baseline"},
                    {"schema_version", baseline_schema_version},
                    {"environment",
                     {{"qmpc", m.env.qmpc},
                      {"compiler", m.env.compiler},
                      {"flags", m.env.flags},
                      {"fp_contract", m.env.fp_contract},
                      {"host", m.env.host}}},
                    {"settings", m.settings},
                    {"scenarios", scenarios}};
  // nlohmann's object keeps its keys sorted; dump(2) puts one value on each line and writes
  // each double as the shortest text that reads back as the same double
  return doc.dump(2) + "\n";
}

measurement parse_baseline(const std::string& text, const std::string& file) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) { // a syntax error, or a number beyond double's range
    fail(file, "(document)", std::string("a qmpc gate baseline (") + e.what() + ")");
  }
  if (const auto repeated = repeated_json_key(text)) fail(file, *repeated, repeated_key_expected);
  if (!doc.is_object() || doc.value("schema", json()) != "qmpc-gate-baseline")
    fail(file, "schema", "a qmpc gate baseline (\"schema\": \"qmpc-gate-baseline\")");
  only_keys(doc, file, "", {"schema", "schema_version", "environment", "settings", "scenarios"});
  if (doc.value("schema_version", json()) != baseline_schema_version)
    fail(file, "schema_version", fmt::format("{}", baseline_schema_version));
  measurement m;
  const json& env = doc.contains("environment") ? doc.at("environment") : json();
  only_keys(env, file, "environment", {"qmpc", "compiler", "flags", "fp_contract", "host"});
  const auto env_string = [&](const char* key) {
    if (!env.contains(key) || !env.at(key).is_string())
      fail(file, std::string("environment.") + key, "a string");
    return env.at(key).get<std::string>();
  };
  m.env = {env_string("qmpc"), env_string("compiler"), env_string("flags"),
           env_string("fp_contract"), env_string("host")};
  if (!doc.contains("settings") || !doc.at("settings").is_object())
    fail(file, "settings", "an object");
  m.settings = doc.at("settings");
  if (!doc.contains("scenarios") || !doc.at("scenarios").is_object())
    fail(file, "scenarios", "an object (scenario -> its metrics)");
  for (const auto& [id, s] : doc.at("scenarios").items()) {
    const std::string at = "scenarios." + id;
    only_keys(s, file, at, {"file", "name", "inputs", "representations"});
    measured_scenario ms;
    ms.id = id;
    ms.file = string_at(s, "file", file, at);
    ms.name = string_at(s, "name", file, at);
    ms.inputs = s.value("inputs", json());
    if (!s.contains("representations") || !s.at("representations").is_object())
      fail(file, at + ".representations", "an object (label -> its metrics)");
    for (const auto& [label, r] : s.at("representations").items()) {
      const std::string rat = at + ".representations." + label;
      only_keys(r, file, rat, {"scalar", "metrics"});
      measured_representation mr;
      mr.label = label;
      mr.scalar = string_at(r, "scalar", file, rat);
      if (!r.contains("metrics") || !r.at("metrics").is_object())
        fail(file, rat + ".metrics", "an object (metric -> value)");
      for (const auto& [name, v] : r.at("metrics").items()) {
        if (find_metric(name) == nullptr)
          fail(file, rat + ".metrics." + name, "a metric this program knows");
        const auto value = decode(v);
        if (!value) fail(file, rat + ".metrics." + name, "a number, \"inf\", \"-inf\" or \"nan\"");
        mr.metrics[name] = *value;
      }
      ms.representations.push_back(std::move(mr));
    }
    m.scenarios.push_back(std::move(ms));
  }
  return m;
}

std::string_view to_string(outcome o) {
  switch (o) {
  case outcome::unchanged: return "unchanged";
  case outcome::within_tolerance: return "within tolerance";
  case outcome::improved: return "improved";
  case outcome::regressed: return "regressed";
  case outcome::requirement_met: return "requirement met";
  case outcome::requirement_broken: return "requirement broken";
  case outcome::missing: return "missing";
  case outcome::added: return "new";
  }
  return "?";
}

bool result::passed() const {
  return std::none_of(findings.begin(), findings.end(), [](const finding& f) { return f.fails; });
}

std::size_t result::count(outcome o) const {
  return static_cast<std::size_t>(std::count_if(findings.begin(), findings.end(),
                                                [o](const finding& f) { return f.what == o; }));
}

std::vector<input_change> diff_inputs(const json& before, const json& after) {
  std::vector<input_change> out;
  const std::function<void(const json&, const json&, const std::string&)> walk =
      [&](const json& a, const json& b, const std::string& path) {
        if (a.is_object() && b.is_object()) {
          std::set<std::string> keys;
          for (const auto& i : a.items()) keys.insert(i.key());
          for (const auto& i : b.items()) keys.insert(i.key());
          for (const auto& k : keys) {
            const std::string p = path.empty() ? k : path + "." + k;
            if (!a.contains(k))
              out.push_back({p, "(absent)", b.at(k).dump()});
            else if (!b.contains(k))
              out.push_back({p, a.at(k).dump(), "(absent)"});
            else
              walk(a.at(k), b.at(k), p);
          }
        } else if (a.is_array() && b.is_array() && a.size() == b.size()) {
          for (std::size_t i = 0; i < a.size(); ++i)
            walk(a[i], b[i], fmt::format("{}[{}]", path, i));
        } else if (a != b) {
          out.push_back({path.empty() ? "(document)" : path, a.dump(), b.dump()});
        }
      };
  walk(before, after, "");
  return out;
}

namespace {

tolerance tolerance_for(const config& cfg, const std::string& scenario,
                        const measured_representation& rep, const metric_info& m) {
  family f = family::double_precision;
  try {
    f = family_of(rep.scalar);
  } catch (const std::exception&) { // a baseline's scalar this program does not know
  }
  tolerance t = default_tolerance(m.kind, f);
  for (const auto& rule : cfg.tolerances) {
    if (!matches(rule.scenario, scenario) || !matches(rule.representation, rep.label) ||
        !metric_matches(rule.metric, m))
      continue;
    if (rule.absolute) t.absolute = *rule.absolute;
    if (rule.relative) t.relative = *rule.relative;
  }
  return t;
}

std::string change_text(double base, double now, better dir) {
  if (!std::isfinite(base) || !std::isfinite(now)) return show(base) + " -> " + show(now);
  std::string rel;
  if (base != 0) {
    // whole percent up to 9999%; beyond, {:.3g} as the check's multiples (+4.02e+09%, not
    // +4024803538%)
    const double percent = 100 * (now - base) / std::fabs(base);
    rel = std::fabs(percent) < 9999.5 ? fmt::format(", {:+.0f}%", percent)
                                      : fmt::format(", {:+.3g}%", percent);
  }
  const char* word = badness(now, dir) > badness(base, dir) ? "worse" : "better";
  return fmt::format("{} -> {} ({} by {}{})", show(base), show(now), word,
                     show(std::fabs(now - base)), rel);
}

finding named(const std::string& scenario, const std::string& rep, const std::string& metric) {
  finding f;
  f.scenario = scenario;
  f.representation = rep;
  f.metric = metric;
  return f;
}

finding compare_metric(const std::string& scenario, const measured_representation& now_rep,
                       const metric_info& m, double base, double now, const tolerance& t) {
  finding f = named(scenario, now_rep.label, std::string(m.name));
  f.baseline = base;
  f.now = now;
  f.tol = t;
  const double b = badness(base, m.direction);
  const double n = badness(now, m.direction);
  const double allowed = t.allowed(base);
  f.rule = fmt::format("no worse than the baseline by more than {} ({} is better)",
                       show_tolerance(t), m.direction == better::lower ? "lower" : "higher");
  // NaN is worse than anything, +-inf included
  const bool nan_base = std::isnan(base);
  const bool nan_now = std::isnan(now);
  if (nan_base || nan_now) {
    f.what = nan_base == nan_now ? outcome::unchanged
             : nan_now           ? outcome::regressed
                                 : outcome::improved;
  } else if (b == n) {
    f.what = outcome::unchanged;
  } else if (n > b) {
    f.what = !(n - b <= allowed) ? outcome::regressed : outcome::within_tolerance;
  } else {
    f.what = !(b - n <= allowed) ? outcome::improved : outcome::within_tolerance;
  }
  f.fails = f.what == outcome::regressed;
  f.message =
      fmt::format("{} / {} / {}: {}, tolerance {}: {}", scenario, now_rep.label, m.name,
                  change_text(base, now, m.direction), show_tolerance(t), to_string(f.what));
  return f;
}

const measured_scenario* find_scenario(const measurement& m, const std::string& id) {
  for (const auto& s : m.scenarios)
    if (s.id == id) return &s;
  return nullptr;
}

const measured_representation* find_rep(const measured_scenario& s, const std::string& label) {
  for (const auto& r : s.representations)
    if (r.label == label) return &r;
  return nullptr;
}

finding presence(const std::string& scenario, const std::string& rep, const std::string& metric,
                 bool in_baseline, const config& cfg) {
  finding f = named(scenario, rep, metric);
  f.what = in_baseline ? outcome::missing : outcome::added;
  f.fails = in_baseline ? !cfg.allow_missing : !cfg.allow_new;
  std::string what =
      metric.empty() ? (rep.empty() ? "the scenario" : "the representation") : "the metric";
  f.rule = in_baseline ? "everything in the baseline is measured (allow_missing: false)"
                       : "everything measured is in the baseline (allow_new: false)";
  if (f.fails == false) f.rule = in_baseline ? "allow_missing: true" : "allow_new: true";
  std::string where = scenario;
  if (!rep.empty()) where += " / " + rep;
  if (!metric.empty()) where += " / " + metric;
  f.message = fmt::format("{}: {} is {}{}", where, what,
                          in_baseline ? "in the baseline but not in this run"
                                      : "in this run but not in the baseline",
                          f.fails ? "" : " (allowed)");
  return f;
}

std::string requirement_words(const requirement& q) {
  std::string rule;
  if (q.at_most) rule = "at most " + show(*q.at_most);
  if (q.at_least)
    rule += (rule.empty() ? "" : " and ") + std::string("at least ") + show(*q.at_least);
  return rule;
}

finding check_requirement(const requirement& q, const std::string& scenario,
                          const measured_representation& r) {
  finding f = named(scenario, r.label, q.metric);
  const std::string rule = requirement_words(q);
  f.rule = "required: " + rule;
  f.limit = q.at_most ? *q.at_most : *q.at_least;
  const auto it = r.metrics.find(q.metric);
  if (it == r.metrics.end()) {
    f.what = outcome::requirement_broken;
    f.fails = true;
    f.message =
        fmt::format("{} / {} / {}: not measured ({}), required {}: {}", scenario, r.label, q.metric,
                    r.metrics.count("data_fits") != 0 && r.metrics.at("data_fits") == 0
                        ? "the format cannot hold the data"
                        : "no Monte Carlo in this run",
                    rule, to_string(f.what));
    return f;
  }
  const double v = it->second;
  f.now = v;
  const bool most_ok = !q.at_most || (!std::isnan(v) && v <= *q.at_most);
  const bool least_ok = !q.at_least || (!std::isnan(v) && v >= *q.at_least);
  f.what = most_ok && least_ok ? outcome::requirement_met : outcome::requirement_broken;
  f.fails = f.what == outcome::requirement_broken;
  f.message = fmt::format("{} / {} / {}: {}, required {}: {}", scenario, r.label, q.metric, show(v),
                          rule, to_string(f.what));
  return f;
}

} // namespace

result compare(const measurement& baseline, const measurement& now, const config& cfg) {
  result out;
  std::vector<bool> matched(cfg.requirements.size(), false);
  const auto env_diff = [&](const char* what, const std::string& a, const std::string& b) {
    if (a != b)
      out.warnings.push_back(fmt::format(
          "the baseline was made with {} {}, this run with {}: numbers may differ for that "
          "reason alone",
          what, a.empty() ? "(none)" : a, b.empty() ? "(none)" : b));
  };
  env_diff("qmpc", baseline.env.qmpc, now.env.qmpc);
  env_diff("the compiler", baseline.env.compiler, now.env.compiler);
  env_diff("the flags", baseline.env.flags, now.env.flags);
  env_diff("-ffp-contract", baseline.env.fp_contract, now.env.fp_contract);
  env_diff("the host", baseline.env.host, now.env.host);
  if (baseline.settings != now.settings)
    for (const auto& c : diff_inputs(baseline.settings, now.settings))
      out.warnings.push_back(
          fmt::format("the gate's settings differ from the baseline's: {}: {} -> {}", c.field,
                      c.before, c.after));
  for (const auto& s : now.scenarios)
    for (const auto& n : s.notes) out.warnings.push_back(n);

  for (const auto& s : now.scenarios) {
    const measured_scenario* b = find_scenario(baseline, s.id);
    if (b == nullptr) {
      out.findings.push_back(presence(s.id, "", "", false, cfg));
    } else {
      scenario_changes ch{s.id, diff_inputs(b->inputs, s.inputs)};
      for (const auto& r : s.representations)
        if (const auto* br = find_rep(*b, r.label); br != nullptr && br->scalar != r.scalar)
          ch.changes.push_back({"representation " + r.label, br->scalar, r.scalar});
      if (!ch.changes.empty()) out.changes.push_back(std::move(ch));
    }
    for (const auto& r : s.representations) {
      const measured_representation* br = b != nullptr ? find_rep(*b, r.label) : nullptr;
      if (b != nullptr && br == nullptr)
        out.findings.push_back(presence(s.id, r.label, "", false, cfg));
      for (const metric_info& m : metrics()) {
        const auto it = r.metrics.find(std::string(m.name));
        const bool here = it != r.metrics.end();
        if (br != nullptr) {
          const auto bt = br->metrics.find(std::string(m.name));
          const bool there = bt != br->metrics.end();
          if (here && there)
            out.findings.push_back(
                compare_metric(s.id, r, m, bt->second, it->second, tolerance_for(cfg, s.id, r, m)));
          else if (here != there)
            out.findings.push_back(presence(s.id, r.label, std::string(m.name), there, cfg));
        }
      }
      // requirements: a matched one whose metric was not measured is broken, not skipped
      for (std::size_t qi = 0; qi < cfg.requirements.size(); ++qi) {
        const requirement& q = cfg.requirements[qi];
        if (!matches(q.scenario, s.id) || !matches(q.representation, r.label)) continue;
        matched[qi] = true;
        out.findings.push_back(check_requirement(q, s.id, r));
      }
    }
    if (b != nullptr)
      for (const auto& br : b->representations)
        if (find_rep(s, br.label) == nullptr)
          out.findings.push_back(presence(s.id, br.label, "", true, cfg));
  }
  for (const auto& b : baseline.scenarios)
    if (find_scenario(now, b.id) == nullptr)
      out.findings.push_back(presence(b.id, "", "", true, cfg));
  // a requirement that matches nothing would loosen the gate unseen
  for (std::size_t qi = 0; qi < cfg.requirements.size(); ++qi) {
    if (matched[qi]) continue;
    const requirement& q = cfg.requirements[qi];
    finding f = named(q.scenario.empty() ? "*" : q.scenario,
                      q.representation.empty() ? "*" : q.representation, q.metric);
    f.what = outcome::requirement_broken;
    f.fails = true;
    f.rule = "requirements[" + std::to_string(qi) + "]: " + requirement_words(q);
    f.message = fmt::format("requirements[{}] ({} {}, scenario {}, representation {}) matches no "
                            "scenario and representation of this run",
                            qi, q.metric, requirement_words(q), f.scenario, f.representation);
    out.findings.push_back(std::move(f));
  }
  return out;
}

} // namespace qmpc::reports::gate
