// Computing a report: the parts (nominal run, precision sweep, Monte-Carlo samples) and their
// merge.

#include "part_shape.hpp"

#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/proofs/certify.hpp>
#include <qmpc/reports/report.hpp>
#include <qmpc/verify/fingerprint.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <map>
#include <memory>
#include <thread>

#ifndef QMPC_VERSION
#define QMPC_VERSION "unknown"
#endif

namespace qmpc::reports {
namespace {

using json = nlohmann::json;
using namespace qmpc::verify;

json to_json_vector(const vector<double>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

json to_json_matrix(const matrix<double>& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) rows.push_back(to_json_vector(m.row(i).transpose()));
  return rows;
}

json optional_vector(const std::optional<vector<double>>& v) {
  return v ? to_json_vector(*v) : json(nullptr);
}

/// Everything the reader needs to know about the scenario, in the units of the file.
json problem_json(const scenario& sc) {
  const mpc_problem& pb = sc.problem;
  const auto& l = pb.limits;
  json j = {{"model",
             {{"states", pb.model.states()},
              {"inputs", pb.model.inputs()},
              {"outputs", pb.model.outputs()},
              {"A", to_json_matrix(pb.model.Am)},
              {"B", to_json_matrix(pb.model.Bm)},
              {"C", to_json_matrix(pb.model.Cm)},
              {"given_in_continuous_time", sc.continuous},
              {"sample_time", sc.sample_time}}},
            {"horizon", {{"prediction", pb.prediction_horizon}, {"control", pb.control_horizon}}},
            {"weights",
             {{"input_rate", to_json_vector(pb.input_rate_weight)},
              {"output", optional_vector(pb.output_weight)}}},
            {"constraints",
             {{"u_min", optional_vector(l.u_min)},
              {"u_max", optional_vector(l.u_max)},
              {"du_min", optional_vector(l.du_min)},
              {"du_max", optional_vector(l.du_max)},
              {"y_min", optional_vector(l.y_min)},
              {"y_max", optional_vector(l.y_max)}}},
            {"solver",
             {{"max_sweeps", pb.solver.max_sweeps},
              {"tolerance", pb.solver.tolerance},
              {"dual_update", to_string(pb.solver.update)},
              {"relaxation", pb.solver.relaxation},
              {"stop", to_string(pb.solver.stop)},
              {"kkt_tolerance", pb.solver.kkt_tolerance},
              {"two_sided", pb.solver.two_sided},
              {"polish_rounds", pb.solver.polish_rounds}}},
            {"options",
             {{"warm_start", pb.options.warm_start},
              {"project_applied_move", pb.options.project_applied_move},
              {"shift_warm_start", pb.options.shift_warm_start}}},
            {"options_in_force", options_in_force(pb)},
            {"initial",
             {{"x", to_json_vector(sc.x)},
              {"xm", optional_vector(sc.xm)},
              {"xm_prev", optional_vector(sc.xm_prev)},
              {"u_prev", to_json_vector(sc.u_prev)}}},
            {"reference", to_json_vector(sc.reference)},
            {"steps", sc.steps},
            {"plant_differs_from_model", sc.plant.has_value()},
            {"envelope", nullptr}};
  if (sc.envelope) {
    const auto box = [](const scenario_box& b) {
      return json{{"min", to_json_vector(b.min)}, {"max", to_json_vector(b.max)}};
    };
    j["envelope"] = {{"state", box(sc.envelope->state)},
                     {"state_increment", box(sc.envelope->state_increment)},
                     {"reference", box(sc.envelope->reference)},
                     {"u_prev", box(sc.envelope->u_prev)}};
  }
  return j;
}

double least_headroom(const representation_check& r) {
  double h = std::numeric_limits<double>::infinity();
  for (const range_entry& e : r.ranges) h = std::min(h, e.headroom_bits);
  return h;
}

/// One row of the precision sweep; a format that cannot hold the controller's offline data is
/// a row that says so.
// A Q format's, f32's or f64's certified ranges over the scenario's envelope (qmpc certify with
// a short sampled run), next to each measured range; null for other types and without an
// envelope.
void attach_certificate(json& representation, const scenario& sc) {
  json certificate = nullptr;
  const scalar_spec spec = parse_scalar_name(representation.at("scalar").get<std::string>());
  std::map<std::string, proofs::tightness> bounds;
  if (proofs::exact_format(spec) && sc.envelope) {
    try {
      const proofs::range_summary c = proofs::certified_ranges(sc, spec);
      json classes = json::array();
      for (const proofs::tightness& t : c.classes) {
        bounds[t.quantity] = t;
        classes.push_back(
            {{"quantity", t.quantity},
             {"bound", t.bound},
             {"observed_in_envelope", t.observed > 0 ? json(t.observed) : json(nullptr)}});
      }
      certificate = {{"status", proofs::to_string(c.verdict)},
                     {"first_failure", c.first_failure},
                     {"classes", std::move(classes)}};
    } catch (const std::exception& e) { // a remedy the certificate does not cover
      certificate = {{"status", proofs::to_string(proofs::certificate_verdict::not_certifiable)},
                     {"first_failure", e.what()},
                     {"classes", json::array()}};
    }
  }
  for (json& q : representation.at("ranges")) {
    const auto it = bounds.find(q.at("quantity").get<std::string>());
    const bool known = it != bounds.end();
    q["certified_max_abs"] = known ? json(it->second.bound) : json(nullptr);
    q["observed_in_envelope_max_abs"] =
        known && it->second.observed > 0 ? json(it->second.observed) : json(nullptr);
  }
  representation["certificate"] = std::move(certificate);
}

json sweep_entry(const representation_check& r) {
  const scalar_spec spec = parse_scalar_name(r.scalar);
  json e = {{"scalar", r.scalar},
            {"word_bits", spec.format.total_bits()},
            {"integer_bits", spec.format.integer_bits},
            {"fraction_bits", spec.format.fraction_bits},
            {"verdict", to_string(r.result)}};
  if (r.unfit) {
    const json none = {{"absolute", nullptr},
                       {"relative_to_range", nullptr},
                       {"bits", nullptr},
                       {"p99_relative_to_range", nullptr}};
    e.update({{"fits", false},
              {"reason", r.unfit->message},
              {"closed_loop_divergence_u", none},
              {"closed_loop_divergence_y", none},
              {"worst_divergence_dU", nullptr},
              {"worst_du_violation_fraction", nullptr},
              {"worst_u_violation_fraction", nullptr},
              {"worst_primal_violation", nullptr},
              {"budget_hits", nullptr},
              {"steps", nullptr},
              {"fixed_events", nullptr},
              {"least_headroom_bits", nullptr}});
    return e;
  }
  e.update({{"fits", true},
            {"reason", nullptr},
            {"closed_loop_divergence_u", to_json(r.loop_u)},
            {"closed_loop_divergence_y", to_json(r.loop_y)},
            {"worst_divergence_dU", finite_or_null(r.worst_divergence_dU)},
            {"worst_du_violation_fraction", finite_or_null(r.worst_du.fraction)},
            {"worst_u_violation_fraction", finite_or_null(r.worst_u.fraction)},
            {"worst_primal_violation", finite_or_null(r.worst_kkt.primal_violation)},
            {"budget_hits", r.budget_hits},
            {"steps", r.steps},
            {"fixed_events", r.events.total()},
            {"least_headroom_bits", finite_or_null(least_headroom(r))}});
  return e;
}

/// One Monte-Carlo sample: what was drawn and how each representation fared.
json sample_entry(std::uint64_t index, const scenario& drawn, const check_report& rep) {
  json reps = json::array();
  for (const representation_check& r : rep.representations) {
    json reasons = json::array();
    for (const finding& f : r.findings) reasons.push_back(f.message);
    // null where nothing ran (the data does not fit) or the value is not finite
    const auto measured = [&](double v) { return r.unfit ? json(nullptr) : finite_or_null(v); };
    reps.push_back({{"scalar", r.scalar},
                    {"verdict", to_string(r.result)},
                    {"worst_du_violation_fraction", measured(r.worst_du.fraction)},
                    {"worst_u_violation_fraction", measured(r.worst_u.fraction)},
                    {"closed_loop_divergence_u_relative", measured(r.loop_u.relative)},
                    {"closed_loop_divergence_u_bits", measured(r.loop_u.bits)},
                    {"closed_loop_divergence_y_relative", measured(r.loop_y.relative)},
                    {"worst_primal_violation", measured(r.worst_kkt.primal_violation)},
                    {"budget_hits", r.budget_hits},
                    {"steps", r.steps},
                    {"sweeps_max", measured(r.sweeps.max)},
                    {"fixed_events", r.events.total()},
                    {"reasons", reasons}});
  }
  return {{"index", index},
          {"xm", optional_vector(drawn.xm)},
          {"xm_prev", optional_vector(drawn.xm_prev)},
          {"reference", to_json_vector(drawn.reference)},
          {"u_prev", to_json_vector(drawn.u_prev)},
          {"reference_loop",
           {{"constrained_steps", rep.constrained_steps},
            {"sweeps_needed_max", rep.sweeps_needed.max},
            {"sweeps_needed_p90", rep.sweeps_needed.p90}}},
          {"representations", reps}};
}

json settings_json(const report_settings& s) {
  return {{"scalars", s.scalars},
          {"steps", s.steps},
          {"monte_carlo_samples", s.monte_carlo},
          {"seed", s.seed},
          {"precision_sweep", s.precision_sweep},
          {"sweep_cap", s.sweep_cap},
          {"accuracy_fraction_of_smallest_rate_limit", s.accuracy}};
}

[[noreturn]] void merge_fail(const std::string& part, const std::string& field,
                             const std::string& expected) {
  throw report_error(part + ": " + field + ": " + expected);
}

/// What the shape cannot say: each list of representations names the run's representations, in
/// its order, and the sweep names the run's formats.
void check_part_contents(const std::string& name, const json& p) {
  const json& settings = p.at("settings");
  const json& scalars = settings.at("scalars");
  const auto same_names = [&](const json& list, const json& names, const std::string& field) {
    for (std::size_t i = 0; i < list.size(); ++i)
      if (list[i].at("scalar") != names[i])
        merge_fail(name, fmt::format("{}[{}].scalar", field, i),
                   fmt::format("{} (as in settings), found {}", names[i].dump(),
                               list[i].at("scalar").dump()));
  };
  const json& scs = p.at("scenarios");
  for (std::size_t s = 0; s < scs.size(); ++s) {
    const std::string at = fmt::format("scenarios[{}]", s);
    if (scs[s].contains("nominal")) {
      same_names(scs[s].at("nominal").at("representations"), scalars,
                 at + ".nominal.representations");
      same_names(scs[s].at("precision_sweep"), settings.at("precision_sweep"),
                 at + ".precision_sweep");
    }
    const json& samples = scs[s].at("samples");
    for (std::size_t i = 0; i < samples.size(); ++i)
      same_names(samples[i].at("representations"), scalars,
                 fmt::format("{}.samples[{}].representations", at, i));
  }
}

const json& member(const std::string& part, const json& obj, const std::string& key,
                   const std::string& field) {
  if (!obj.is_object() || !obj.contains(key)) merge_fail(part, field, "missing");
  return obj.at(key);
}

/// Percentiles over the samples that have a number, and how many those are (null when none).
json spread(const std::vector<double>& values) {
  if (values.empty()) return {{"p50", nullptr}, {"p90", nullptr}, {"max", nullptr}, {"samples", 0}};
  const percentiles p = percentiles_of(values);
  return {{"p50", p.p50}, {"p90", p.p90}, {"max", p.max}, {"samples", values.size()}};
}

/// Per representation, over all samples. A sample without a number (the data did not fit, or
/// the value was not finite) is left out of the percentiles, and each says over how many
/// samples it is taken; the verdict counts take every sample.
json monte_carlo_summary(const json& samples, const std::vector<std::string>& scalars) {
  json out = json::array();
  for (std::size_t r = 0; r < scalars.size(); ++r) {
    int pass = 0, warn = 0, fail = 0;
    std::vector<double> du, div;
    long long hits = 0, steps = 0;
    std::uint64_t events = 0;
    double worst = -1;
    json worst_index = nullptr;
    for (const json& s : samples) {
      const json& e = s.at("representations").at(r);
      const std::string v = e.at("verdict").get<std::string>();
      (v == "pass" ? pass : (v == "warn" ? warn : fail))++;
      if (const json& x = e.at("worst_du_violation_fraction"); x.is_number())
        du.push_back(x.get<double>());
      if (const json& x = e.at("closed_loop_divergence_u_relative"); x.is_number()) {
        div.push_back(x.get<double>());
        if (x.get<double>() > worst) {
          worst = x.get<double>();
          worst_index = s.at("index");
        }
      }
      hits += e.at("budget_hits").get<long long>();
      steps += e.at("steps").get<long long>();
      events += e.at("fixed_events").get<std::uint64_t>();
    }
    out.push_back(
        {{"scalar", scalars[r]},
         {"pass", pass},
         {"warn", warn},
         {"fail", fail},
         {"worst_du_violation_fraction", spread(du)},
         {"closed_loop_divergence_u_relative", spread(div)},
         {"budget_hit_rate",
          steps > 0 ? json(static_cast<double>(hits) / static_cast<double>(steps)) : json(nullptr)},
         {"fixed_events", events},
         {"worst_sample", worst_index}});
  }
  return out;
}

} // namespace

check_settings check_settings_of(const report_settings& s, std::vector<std::string> scalars) {
  check_settings c;
  c.scalars = std::move(scalars);
  c.steps = s.steps;
  c.sweep_cap = s.sweep_cap;
  c.accuracy = s.accuracy;
  return c;
}

shard_spec parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  shard_spec s;
  const auto number = [](std::string_view t, int& out) {
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
    return ec == std::errc() && p == t.data() + t.size();
  };
  const std::string_view v(text);
  if (slash == std::string::npos || !number(v.substr(0, slash), s.index) ||
      !number(v.substr(slash + 1), s.count) || s.count < 1 || s.count > 100000 || s.index < 1 ||
      s.index > s.count)
    throw std::invalid_argument(
        "expected K/N with 1 <= K <= N <= 100000 (for example 2/4), found '" + printable(text) +
        "'");
  return s;
}

std::vector<std::string> default_precision_sweep() { return word_splits(32); }

std::string fingerprint_of(const std::string& bytes) {
  return fmt::format("{:016x}", fnv1a().add_bytes(bytes).value());
}

report_scenario load_report_scenario(const std::string& path) {
  const std::string text = read_scenario_text(path);
  return {parse_scenario(text, path), fingerprint_of(text)};
}

verify::work_estimate estimate_report(const std::vector<report_scenario>& scenarios,
                                      const report_settings& settings) {
  const check_settings check = check_settings_of(settings, settings.scalars);
  const auto n_parts = static_cast<std::uint64_t>(settings.shard.count);
  const auto my_part = static_cast<std::uint64_t>(settings.shard.index - 1);
  std::uint64_t samples = 0;
  for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(settings.monte_carlo); ++i)
    if (i % n_parts == my_part) ++samples;
  verify::work_estimate w;
  for (const report_scenario& rs : scenarios) {
    if (settings.shard.index == 1) {
      w += verify::estimate_check(rs.sc, check,
                                  settings.scalars.size() + settings.precision_sweep.size());
      // each certifiable representation's certified ranges (attach_certificate)
      if (rs.sc.envelope)
        for (const std::string& name : settings.scalars)
          if (proofs::exact_format(parse_scalar_name(name))) {
            const verify::work_estimate cert = verify::estimate_certify(
                rs.sc, proofs::sampled_inputs(rs.sc, proofs::range_summary_options()), false);
            w.qps += cert.qps;
            w.loops += cert.loops;
            w.steps += cert.steps;
            w.macs += cert.macs;
          }
    }
    const verify::work_estimate one = verify::estimate_check(rs.sc, check, settings.scalars.size());
    w.loops += samples * one.loops;
    w.steps += samples * one.steps;
    w.macs += static_cast<double>(samples) * one.macs;
  }
  return w;
}

json compute_report_part(const std::vector<report_scenario>& scenarios,
                         const report_settings& settings) {
  for (const auto& name : settings.scalars) (void)parse_scalar_name(name);
  for (const auto& name : settings.precision_sweep) {
    if (parse_scalar_name(name).kind != scalar_spec::family::fixed)
      throw scalar_name_error("precision sweep: '" + printable(name) +
                              "' is not a fixed-point format");
  }
  if (settings.monte_carlo > 0)
    for (const report_scenario& rs : scenarios)
      if (!rs.sc.envelope)
        throw scenario_error(rs.sc.file, "envelope",
                             "an envelope (boxes for state, reference, u_prev) for --monte-carlo");
  const bool first = settings.shard.index == 1;
  const auto n_parts = static_cast<std::uint64_t>(settings.shard.count);
  const auto my_part = static_cast<std::uint64_t>(settings.shard.index - 1);
  const int threads = settings.threads > 0
                          ? settings.threads
                          : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));

  // Phase 1: per scenario its check session (the reference loop, part 1 only) and this part's
  // Monte-Carlo samples. Phase 2: each representation of the nominal run and of the sweep.
  enum class job_kind { session, sample, nominal, sweep };
  struct job {
    job_kind kind;
    std::size_t scenario;
    std::uint64_t index; ///< sample index, or the representation's index in its list
  };
  std::vector<job> phase1, phase2;
  for (std::size_t s = 0; s < scenarios.size(); ++s) {
    if (first) {
      phase1.push_back({job_kind::session, s, 0});
      for (std::size_t i = 0; i < settings.scalars.size(); ++i)
        phase2.push_back({job_kind::nominal, s, i});
      for (std::size_t i = 0; i < settings.precision_sweep.size(); ++i)
        phase2.push_back({job_kind::sweep, s, i});
    }
    for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(settings.monte_carlo); ++i)
      if (i % n_parts == my_part) phase1.push_back({job_kind::sample, s, i});
  }
  std::vector<std::unique_ptr<check_session>> sessions(scenarios.size());
  std::vector<std::vector<representation_check>> nominal(scenarios.size()), sweep(scenarios.size());
  for (std::size_t s = 0; s < scenarios.size(); ++s) {
    nominal[s].resize(settings.scalars.size());
    sweep[s].resize(settings.precision_sweep.size());
  }
  std::vector<std::vector<json>> samples(scenarios.size());
  std::vector<json> sample_results(phase1.size());
  const check_settings check = check_settings_of(settings, settings.scalars);
  const auto run = [&](const job& jb, std::size_t slot) {
    const scenario& sc = scenarios[jb.scenario].sc;
    try {
      switch (jb.kind) {
      case job_kind::session:
        sessions[jb.scenario] = std::make_unique<check_session>(sc, check);
        break;
      case job_kind::sample: {
        const scenario drawn = draw_from_envelope(sc, settings.seed, jb.index);
        sample_results[slot] = sample_entry(jb.index, drawn, run_check(drawn, check));
        break;
      }
      case job_kind::nominal:
        nominal[jb.scenario][jb.index] = sessions[jb.scenario]->check(settings.scalars[jb.index]);
        break;
      case job_kind::sweep:
        sweep[jb.scenario][jb.index] =
            sessions[jb.scenario]->check(settings.precision_sweep[jb.index]);
        break;
      }
    } catch (const setup_error& e) {
      throw report_error(sc.file + ": " + e.what());
    }
  };
  const std::size_t total = phase1.size() + phase2.size();
  const auto progress_from = [&](std::size_t offset) {
    return [&settings, offset, total](std::size_t done, std::size_t) {
      if (settings.progress) settings.progress(offset + done, total);
    };
  };
  parallel_for(
      phase1.size(), threads, [&](std::size_t j) { run(phase1[j], j); }, progress_from(0));
  parallel_for(
      phase2.size(), threads, [&](std::size_t j) { run(phase2[j], j); },
      progress_from(phase1.size()));
  for (std::size_t j = 0; j < phase1.size(); ++j)
    if (phase1[j].kind == job_kind::sample)
      samples[phase1[j].scenario].push_back(std::move(sample_results[j]));

  json out_scenarios = json::array();
  for (std::size_t s = 0; s < scenarios.size(); ++s) {
    const scenario& sc = scenarios[s].sc;
    json entry = {{"file", sc.file}, {"fingerprint", scenarios[s].fingerprint}};
    if (first) {
      entry["name"] = sc.name;
      entry["description"] = sc.description;
      entry["warnings"] = sc.warnings;
      entry["problem"] = problem_json(sc);
      entry["nominal"] = to_json(sessions[s]->report(std::move(nominal[s])));
      for (json& r : entry["nominal"]["representations"]) attach_certificate(r, sc);
      json rows = json::array();
      for (const representation_check& r : sweep[s]) rows.push_back(sweep_entry(r));
      entry["precision_sweep"] = std::move(rows);
    }
    entry["samples"] = std::move(samples[s]);
    out_scenarios.push_back(std::move(entry));
  }
  return {{"schema", "qmpc-report-part"},
          {"schema_version", report_schema_version},
          {"part", {{"index", settings.shard.index}, {"count", settings.shard.count}}},
          {"settings", settings_json(settings)},
          {"scenarios", out_scenarios}};
}

json merge_report_parts(const std::vector<std::pair<std::string, json>>& parts) {
  if (parts.empty()) throw report_error("merge: expected at least one part");
  const std::string& name0 = parts.front().first;
  const json& p0 = parts.front().second;
  int count = 0;
  std::map<int, const std::pair<std::string, json>*> by_index;
  json inputs;
  for (const auto& named : parts) {
    const std::string& name = named.first;
    const json& p = named.second;
    if (!p.is_object() || p.value("schema", json()) != "qmpc-report-part")
      merge_fail(name, "schema", "a qmpc report part (\"schema\": \"qmpc-report-part\")");
    if (p.value("schema_version", json()) != report_schema_version)
      merge_fail(name, "schema_version",
                 fmt::format("{} (the version this program writes)", report_schema_version));
    try {
      check_part_shape(p); // every field, every type: parts come from other machines
    } catch (const jshape::mismatch& e) {
      throw report_error(name + ": " + e.what());
    }
    check_part_contents(name, p);
    const json& part = member(name, p, "part", "part");
    const json& idx = member(name, part, "index", "part.index");
    const json& cnt = member(name, part, "count", "part.count");
    if (!idx.is_number_integer() || !cnt.is_number_integer() || cnt.get<int>() < 1 ||
        idx.get<int>() < 1 || idx.get<int>() > cnt.get<int>())
      merge_fail(name, "part", "integers index and count with 1 <= index <= count");
    if (count == 0) count = cnt.get<int>();
    if (cnt.get<int>() != count)
      merge_fail(name, "part.count",
                 fmt::format("{} (as in {}), found {}", count, name0, cnt.get<int>()));
    if (member(name, p, "settings", "settings") != p0.at("settings"))
      merge_fail(name, "settings", "the same settings as " + name0);
    json in = json::array();
    const json& scs = member(name, p, "scenarios", "scenarios");
    if (!scs.is_array()) merge_fail(name, "scenarios", "an array");
    for (const json& s : scs)
      in.push_back({member(name, s, "file", "scenarios[].file"),
                    member(name, s, "fingerprint", "scenarios[].fingerprint")});
    if (inputs.is_null()) inputs = in;
    if (in != inputs)
      merge_fail(name, "scenarios", "the same scenario files (name and content) as " + name0);
    if (!by_index.emplace(idx.get<int>(), &named).second)
      merge_fail(
          name, "part.index",
          fmt::format("each part once; part {} of {} is given twice", idx.get<int>(), count));
  }
  for (int k = 1; k <= count; ++k)
    if (by_index.count(k) == 0)
      merge_fail(name0, "part",
                 fmt::format("all {} parts; part {} of {} is missing", count, k, count));

  const auto& [first_name, first] = *by_index.at(1);
  const json& settings = first.at("settings");
  const auto samples_expected = settings.at("monte_carlo_samples").get<std::uint64_t>();
  std::vector<std::string> scalars = settings.at("scalars").get<std::vector<std::string>>();
  json out_scenarios = json::array();
  for (std::size_t s = 0; s < inputs.size(); ++s) {
    const json& head = first.at("scenarios").at(s);
    json entry;
    for (const char* key : {"file", "fingerprint", "name", "description", "warnings", "problem",
                            "nominal", "precision_sweep"})
      entry[key] = member(first_name, head, key, std::string("scenarios[].") + key);
    entry["provenance"] = {
        {"nominal", "measured: closed-loop simulation, every step judged in 50 digits on the "
                    "exact QP"},
        {"nominal.reference.kkt_certificate_worst",
         "certified: KKT residuals of the exact optimum, evaluated in 50 digits"},
        {"nominal.representations[].ranges", "measured: values seen in the closed loop"},
        {"precision_sweep", "measured"},
        {"monte_carlo", "measured"}};
    std::map<std::uint64_t, json> samples;
    for (const auto& [k, named] : by_index) {
      const json& list_k =
          member(named->first, named->second.at("scenarios").at(s), "samples", "samples");
      if (!list_k.is_array()) merge_fail(named->first, "samples", "an array");
      for (const json& smp : list_k) {
        const auto i = member(named->first, smp, "index", "samples[].index").get<std::uint64_t>();
        if (i >= samples_expected)
          merge_fail(named->first, "samples[].index",
                     fmt::format("an index below {} (the samples of the run), found {}",
                                 samples_expected, i));
        if (i % static_cast<std::uint64_t>(count) != static_cast<std::uint64_t>(k - 1) ||
            !samples.emplace(i, smp).second)
          merge_fail(named->first, "samples[].index",
                     fmt::format("sample {} only once, in part {}", i,
                                 i % static_cast<std::uint64_t>(count) + 1));
      }
    }
    if (samples.size() != samples_expected)
      merge_fail(
          first_name, "samples",
          fmt::format("{} Monte-Carlo samples in all, found {}", samples_expected, samples.size()));
    json list = json::array();
    for (auto& [i, smp] : samples) list.push_back(std::move(smp));
    if (samples_expected > 0) {
      entry["monte_carlo"] = {{"samples", samples_expected},
                              {"seed", settings.at("seed")},
                              {"summary", monte_carlo_summary(list, scalars)},
                              {"per_sample", std::move(list)}};
    } else {
      entry["monte_carlo"] = nullptr;
    }
    out_scenarios.push_back(std::move(entry));
  }
  return {{"schema", "qmpc-report"},
          {"schema_version", report_schema_version},
          {"generator", std::string("qmpc ") + QMPC_VERSION},
          {"settings", settings},
          {"scenarios", std::move(out_scenarios)}};
}

json compute_report(const std::vector<report_scenario>& scenarios, report_settings settings) {
  settings.shard = {1, 1};
  // through text, exactly as a part written to a file and read back by `qmpc merge`
  json part = json::parse(compute_report_part(scenarios, settings).dump());
  return merge_report_parts({{"(this run)", std::move(part)}});
}

std::string report_json_text(const json& report) { return report.dump(2) + "\n"; }

} // namespace qmpc::reports
