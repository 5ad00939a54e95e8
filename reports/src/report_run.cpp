// Computing a report: the parts (nominal run, precision sweep, Monte-Carlo samples) and their
// merge.

#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/reports/report.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

#ifndef QMPC_VERSION
#define QMPC_VERSION "unknown"
#endif

namespace qmpc::reports {
namespace {

using json = nlohmann::json;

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
            {"solver", {{"max_sweeps", pb.solver.max_sweeps}, {"tolerance", pb.solver.tolerance}}},
            {"options",
             {{"warm_start", pb.options.warm_start},
              {"project_applied_move", pb.options.project_applied_move}}},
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

check_settings check_settings_of(const report_settings& s, std::vector<std::string> scalars) {
  check_settings c;
  c.scalars = std::move(scalars);
  c.steps = s.steps;
  c.sweep_cap = s.sweep_cap;
  c.accuracy = s.accuracy;
  return c;
}

double least_headroom(const representation_check& r) {
  double h = std::numeric_limits<double>::infinity();
  for (const range_entry& e : r.ranges) h = std::min(h, e.headroom_bits);
  return h;
}

/// One row of the precision sweep.
json sweep_entry(const representation_check& r) {
  const scalar_spec spec = parse_scalar_name(r.scalar);
  return {{"scalar", r.scalar},
          {"fits", true},
          {"reason", nullptr},
          {"word_bits", 1 + spec.integer_bits + spec.fraction_bits},
          {"integer_bits", spec.integer_bits},
          {"fraction_bits", spec.fraction_bits},
          {"verdict", r.verdict},
          {"closed_loop_divergence_u", to_json(r.loop_u)},
          {"closed_loop_divergence_y", to_json(r.loop_y)},
          {"worst_divergence_dU", r.worst_divergence_dU},
          {"worst_du_violation_fraction", r.worst_du.fraction},
          {"worst_u_violation_fraction", r.worst_u.fraction},
          {"worst_primal_violation", r.worst_kkt.primal_violation},
          {"budget_hits", r.budget_hits},
          {"steps", r.steps},
          {"fixed_events", r.events.total()},
          {"least_headroom_bits", finite_or_null(least_headroom(r))}};
}

/// A format of the sweep that cannot hold the controller's offline data: a result, not an error.
json unfit_entry(const std::string& name, const std::string& reason) {
  const scalar_spec spec = parse_scalar_name(name);
  const json none = {{"absolute", nullptr}, {"relative_to_range", nullptr}, {"bits", nullptr}};
  return {{"scalar", name},
          {"word_bits", 1 + spec.integer_bits + spec.fraction_bits},
          {"integer_bits", spec.integer_bits},
          {"fraction_bits", spec.fraction_bits},
          {"fits", false},
          {"reason", reason},
          {"verdict", "fail"},
          {"closed_loop_divergence_u", none},
          {"closed_loop_divergence_y", none},
          {"worst_divergence_dU", nullptr},
          {"worst_du_violation_fraction", nullptr},
          {"worst_u_violation_fraction", nullptr},
          {"worst_primal_violation", nullptr},
          {"budget_hits", nullptr},
          {"steps", nullptr},
          {"fixed_events", nullptr},
          {"least_headroom_bits", nullptr}};
}

/// The precision sweep: all formats in one check; when one of them cannot hold the offline
/// data, format by format so that the others still give their results.
json precision_sweep(const scenario& sc, const report_settings& settings) {
  json rows = json::array();
  try {
    for (const representation_check& r :
         run_check(sc, check_settings_of(settings, settings.precision_sweep)).representations)
      rows.push_back(sweep_entry(r));
    return rows;
  } catch (const setup_error&) {
    rows = json::array();
  }
  for (const std::string& name : settings.precision_sweep) {
    try {
      for (const representation_check& r :
           run_check(sc, check_settings_of(settings, {name})).representations)
        rows.push_back(sweep_entry(r));
    } catch (const setup_error& e) {
      rows.push_back(unfit_entry(name, e.what()));
    }
  }
  return rows;
}

/// One Monte-Carlo sample: what was drawn and how each representation fared.
json sample_entry(std::uint64_t index, const scenario& drawn, const check_report& rep) {
  json reps = json::array();
  for (const representation_check& r : rep.representations) {
    reps.push_back({{"scalar", r.scalar},
                    {"verdict", r.verdict},
                    {"worst_du_violation_fraction", r.worst_du.fraction},
                    {"worst_u_violation_fraction", r.worst_u.fraction},
                    {"closed_loop_divergence_u_relative", r.loop_u.relative},
                    {"closed_loop_divergence_u_bits", r.loop_u.bits},
                    {"closed_loop_divergence_y_relative", r.loop_y.relative},
                    {"worst_primal_violation", r.worst_kkt.primal_violation},
                    {"budget_hits", r.budget_hits},
                    {"steps", r.steps},
                    {"sweeps_max", r.sweeps.max},
                    {"fixed_events", r.events.total()},
                    {"reasons", r.reasons}});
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

/// Runs jobs 0..n-1 on `threads` workers; reports progress from the calling thread; rethrows
/// the first exception a job threw.
void run_jobs(std::size_t n, int threads, const std::function<void(std::size_t)>& job,
              const std::function<void(std::size_t, std::size_t)>& progress) {
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex m;
  std::condition_variable cv;
  std::exception_ptr failure;
  const auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        job(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
        next = n; // stop handing out work
      }
      {
        const std::lock_guard<std::mutex> lock(m);
        ++done;
      }
      cv.notify_one();
    }
  };
  const auto count = static_cast<std::size_t>(std::max(1, threads));
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < std::min(count, n); ++t) pool.emplace_back(worker);
  {
    std::unique_lock<std::mutex> lock(m);
    std::size_t shown = 0;
    while (done < n && !failure) {
      cv.wait(lock, [&] { return done != shown || failure; });
      shown = done;
      if (progress && !failure) {
        lock.unlock();
        progress(shown, n);
        lock.lock();
      }
    }
  }
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

[[noreturn]] void merge_fail(const std::string& part, const std::string& field,
                             const std::string& expected) {
  throw report_error(part + ": " + field + ": " + expected);
}

const json& member(const std::string& part, const json& obj, const std::string& key,
                   const std::string& field) {
  if (!obj.is_object() || !obj.contains(key)) merge_fail(part, field, "missing");
  return obj.at(key);
}

/// Per representation, over all samples.
json monte_carlo_summary(const json& samples, const std::vector<std::string>& scalars) {
  json out = json::array();
  for (std::size_t r = 0; r < scalars.size(); ++r) {
    int pass = 0, warn = 0, fail = 0;
    std::vector<double> du, div;
    long long hits = 0, steps = 0;
    std::uint64_t events = 0;
    double worst = -1;
    long long worst_index = -1;
    for (const json& s : samples) {
      const json& e = s.at("representations").at(r);
      const std::string v = e.at("verdict").get<std::string>();
      (v == "pass" ? pass : (v == "warn" ? warn : fail))++;
      du.push_back(e.at("worst_du_violation_fraction").get<double>());
      const double d = e.at("closed_loop_divergence_u_relative").get<double>();
      div.push_back(d);
      hits += e.at("budget_hits").get<long long>();
      steps += e.at("steps").get<long long>();
      events += e.at("fixed_events").get<std::uint64_t>();
      if (d > worst) {
        worst = d;
        worst_index = s.at("index").get<long long>();
      }
    }
    const percentiles pdu = percentiles_of(du);
    const percentiles pdiv = percentiles_of(div);
    out.push_back(
        {{"scalar", scalars[r]},
         {"pass", pass},
         {"warn", warn},
         {"fail", fail},
         {"worst_du_violation_fraction", {{"p50", pdu.p50}, {"p90", pdu.p90}, {"max", pdu.max}}},
         {"closed_loop_divergence_u_relative",
          {{"p50", pdiv.p50}, {"p90", pdiv.p90}, {"max", pdiv.max}}},
         {"budget_hit_rate",
          steps > 0 ? static_cast<double>(hits) / static_cast<double>(steps) : 0.0},
         {"fixed_events", events},
         {"worst_sample", worst_index}});
  }
  return out;
}

} // namespace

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

std::vector<std::string> default_precision_sweep() {
  std::vector<std::string> names;
  for (const int f : {8, 12, 14, 16, 18, 20, 22, 24, 26, 28})
    names.push_back(fmt::format("q{}.{}", 31 - f, f));
  return names;
}

std::string fingerprint_of(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", h);
}

report_scenario load_report_scenario(const std::string& path) {
  const std::string text = read_scenario_text(path);
  return {parse_scenario(text, path), fingerprint_of(text)};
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

  // the jobs: per scenario nominal + sweep (part 1 only), then this part's samples
  struct job {
    std::size_t scenario;
    int kind; // 0 nominal, 1 sweep, 2 sample
    std::uint64_t sample;
  };
  std::vector<job> jobs;
  for (std::size_t s = 0; s < scenarios.size(); ++s) {
    if (first) {
      jobs.push_back({s, 0, 0});
      if (!settings.precision_sweep.empty()) jobs.push_back({s, 1, 0});
    }
    for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(settings.monte_carlo); ++i)
      if (i % n_parts == my_part) jobs.push_back({s, 2, i});
  }
  std::vector<json> results(jobs.size());
  const auto run_job = [&](const job& jb, const scenario& sc, std::size_t j) {
    if (jb.kind == 0) {
      results[j] = to_json(run_check(sc, check_settings_of(settings, settings.scalars)));
    } else if (jb.kind == 1) {
      results[j] = precision_sweep(sc, settings);
    } else {
      const scenario drawn = draw_from_envelope(sc, settings.seed, jb.sample);
      results[j] = sample_entry(jb.sample, drawn,
                                run_check(drawn, check_settings_of(settings, settings.scalars)));
    }
  };
  const auto run = [&](std::size_t j) {
    const job& jb = jobs[j];
    const scenario& sc = scenarios[jb.scenario].sc;
    try {
      run_job(jb, sc, j);
    } catch (const setup_error& e) {
      throw report_error(sc.file + ": " + e.what());
    }
  };
  const int threads = settings.threads > 0
                          ? settings.threads
                          : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  run_jobs(jobs.size(), threads, run, settings.progress);

  json out_scenarios = json::array();
  for (std::size_t s = 0; s < scenarios.size(); ++s) {
    const scenario& sc = scenarios[s].sc;
    json entry = {{"file", sc.file}, {"fingerprint", scenarios[s].fingerprint}};
    json samples = json::array();
    for (std::size_t j = 0; j < jobs.size(); ++j) {
      if (jobs[j].scenario != s) continue;
      if (jobs[j].kind == 0) {
        entry["name"] = sc.name;
        entry["description"] = sc.description;
        entry["warnings"] = sc.warnings;
        entry["problem"] = problem_json(sc);
        entry["nominal"] = std::move(results[j]);
      } else if (jobs[j].kind == 1) {
        entry["precision_sweep"] = std::move(results[j]);
      } else {
        samples.push_back(std::move(results[j]));
      }
    }
    if (first && settings.precision_sweep.empty()) entry["precision_sweep"] = json::array();
    entry["samples"] = std::move(samples);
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
