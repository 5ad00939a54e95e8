#include <qmpc/core/closed_loop.hpp>
#include <qmpc/core/model.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/scalar_names.hpp>

#include <nlohmann/json.hpp>

#include <Eigen/QR>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

namespace qmpc {
namespace {

using json = nlohmann::json;

class reader {
public:
  explicit reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& expected) const {
    throw scenario_error(file_, field, expected);
  }

  /// Warns about keys of `obj` (at `where`) that are not in `known`.
  void known_keys(const json& obj, const std::string& where, const std::set<std::string>& known,
                  std::vector<std::string>& warnings) const {
    for (const auto& item : obj.items())
      if (known.count(item.key()) == 0)
        warnings.push_back(file_ + ": " + (where.empty() ? "" : where + ".") +
                           printable(item.key()) + ": unknown field, ignored");
  }

  const json& object(const json& parent, const std::string& key, const std::string& field) const {
    const auto it = parent.find(key);
    if (it == parent.end()) fail(field, "missing (expected an object)");
    if (!it->is_object()) fail(field, std::string("expected an object, found ") + it->type_name());
    return *it;
  }

  double number(const json& v, const std::string& field) const {
    if (!v.is_number()) fail(field, std::string("expected a number, found ") + describe(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(field, "expected a finite number");
    return d;
  }

  /// One of two named settings, by the name to_string gives it; the first is the default.
  template <class E>
  E choice(const json& v, const std::string& field, E first, E second,
           const char* first_note = "") const {
    if (v == to_string(first)) return first;
    if (v == to_string(second)) return second;
    fail(field, std::string("expected \"") + to_string(first) + "\"" + first_note + " or \"" +
                    to_string(second) + "\"");
  }

  int integer(const json& v, const std::string& field, int lo, int hi) const {
    if (!v.is_number_integer())
      fail(field, "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) +
                      ", found " + describe(v));
    const auto i = v.get<long long>();
    if (i < lo || i > hi)
      fail(field, "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) +
                      ", found " + std::to_string(i));
    return static_cast<int>(i);
  }

  /// A vector of `size` numbers; a single number stands for all entries when allowed.
  vector<double> numbers(const json& v, const std::string& field, Eigen::Index size,
                         bool scalar_allowed) const {
    if (scalar_allowed && v.is_number()) {
      return vector<double>::Constant(size, number(v, field));
    }
    if (!v.is_array())
      fail(field, "expected an array of " + std::to_string(size) + " numbers" +
                      (scalar_allowed ? " (or one number for all)" : "") + ", found " +
                      describe(v));
    if (static_cast<Eigen::Index>(v.size()) != size)
      fail(field,
           "expected " + std::to_string(size) + " numbers, found " + std::to_string(v.size()));
    vector<double> out(size);
    for (Eigen::Index i = 0; i < size; ++i)
      out(i) = number(v[static_cast<std::size_t>(i)], field + "[" + std::to_string(i) + "]");
    return out;
  }

  /// A matrix given as an array of rows; `rows`/`cols` < 0 means "any, up to max".
  matrix<double> rows_of(const json& v, const std::string& field, Eigen::Index rows,
                         Eigen::Index cols, int max_rows, int max_cols) const {
    if (!v.is_array() || v.empty() || !v[0].is_array())
      fail(field, "expected a non-empty array of rows (arrays of numbers), found " + describe(v));
    const auto r = static_cast<Eigen::Index>(v.size());
    const auto c = static_cast<Eigen::Index>(v[0].size());
    if (rows >= 0 && r != rows)
      fail(field, "expected " + std::to_string(rows) + " rows, found " + std::to_string(r));
    if (r > max_rows)
      fail(field,
           "expected at most " + std::to_string(max_rows) + " rows, found " + std::to_string(r));
    if (cols >= 0 && c != cols)
      fail(field + "[0]",
           "expected " + std::to_string(cols) + " columns, found " + std::to_string(c));
    if (c < 1 || c > max_cols)
      fail(field + "[0]",
           "expected 1 to " + std::to_string(max_cols) + " columns, found " + std::to_string(c));
    matrix<double> m(r, c);
    for (Eigen::Index i = 0; i < r; ++i) {
      const json& row = v[static_cast<std::size_t>(i)];
      const std::string rf = field + "[" + std::to_string(i) + "]";
      if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != c)
        fail(rf, "expected a row of " + std::to_string(c) + " numbers, found " + describe(row));
      for (Eigen::Index j = 0; j < c; ++j)
        m(i, j) = number(row[static_cast<std::size_t>(j)], rf + "[" + std::to_string(j) + "]");
    }
    return m;
  }

  static std::string describe(const json& v) {
    if (v.is_array()) return "an array of " + std::to_string(v.size());
    if (v.is_string()) return "the string \"" + printable(v.get<std::string>()) + "\"";
    if (v.is_number()) return "the number " + v.dump();
    return v.type_name();
  }

  [[nodiscard]] const std::string& file() const { return file_; }

private:
  std::string file_;
};

plant_model read_model(const reader& rd, const json& m, const std::string& where) {
  plant_model pm;
  pm.Am = rd.rows_of(m.at("A"), where + ".A", -1, -1, scenario_limits::max_states,
                     scenario_limits::max_states);
  if (pm.Am.rows() != pm.Am.cols())
    rd.fail(where + ".A", "expected a square matrix, found " + std::to_string(pm.Am.rows()) +
                              " x " + std::to_string(pm.Am.cols()));
  pm.Bm = rd.rows_of(m.at("B"), where + ".B", pm.Am.rows(), -1, scenario_limits::max_states,
                     scenario_limits::max_inputs);
  pm.Cm = rd.rows_of(m.at("C"), where + ".C", -1, pm.Am.cols(), scenario_limits::max_outputs,
                     scenario_limits::max_states);
  return pm;
}

void require_keys(const reader& rd, const json& obj, const std::string& where,
                  std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (!obj.contains(k)) rd.fail(where + "." + k, "missing");
}

void read_simulation(const reader& rd, const json& doc, scenario& sc) {
  const Eigen::Index n = sc.problem.model.states();
  const Eigen::Index p = sc.problem.model.inputs();
  const Eigen::Index q = sc.problem.model.outputs();
  const json& sim = rd.object(doc, "simulation", "simulation");
  rd.known_keys(sim, "simulation", {"steps", "plant"}, sc.warnings);
  if (sim.contains("steps"))
    sc.steps = rd.integer(sim["steps"], "simulation.steps", 0, scenario_limits::max_steps);
  if (sim.contains("plant")) {
    const json& pl = rd.object(sim, "plant", "simulation.plant");
    rd.known_keys(pl, "simulation.plant", {"A", "B", "C"}, sc.warnings);
    require_keys(rd, pl, "simulation.plant", {"A", "B", "C"});
    plant_model truth = read_model(rd, pl, "simulation.plant");
    if (truth.states() != n || truth.inputs() != p || truth.outputs() != q)
      rd.fail("simulation.plant", "expected the model's dimensions (" + std::to_string(n) +
                                      " states, " + std::to_string(p) + " inputs, " +
                                      std::to_string(q) + " outputs)");
    if (sc.continuous) truth = discretize_zoh(truth, sc.sample_time);
    sc.plant = truth;
  }
}

/// The plant state the scenario starts from (xm, or the one that reproduces y), and xm_prev.
std::pair<vector<double>, vector<double>> initial_plant_state(const scenario& sc);

void read_envelope(const reader& rd, const json& doc, scenario& sc) {
  const json& e = rd.object(doc, "envelope", "envelope");
  rd.known_keys(e, "envelope", {"state", "state_increment", "reference", "u_prev"}, sc.warnings);
  const auto [xm, xm_prev] = initial_plant_state(sc);
  const auto box = [&](const char* key, const vector<double>& nominal) -> scenario_box {
    if (!e.contains(key)) return {nominal, nominal};
    const std::string f = std::string("envelope.") + key;
    const json& b = rd.object(e, key, f);
    rd.known_keys(b, f, {"min", "max"}, sc.warnings);
    require_keys(rd, b, f, {"min", "max"});
    scenario_box out{rd.numbers(b["min"], f + ".min", nominal.size(), true),
                     rd.numbers(b["max"], f + ".max", nominal.size(), true)};
    for (Eigen::Index j = 0; j < nominal.size(); ++j)
      if (out.min(j) > out.max(j))
        rd.fail(f + ".min[" + std::to_string(j) + "]",
                "expected at most " + f + ".max[" + std::to_string(j) +
                    "] = " + std::to_string(out.max(j)) + ", found " + std::to_string(out.min(j)));
    return out;
  };
  scenario_envelope env{box("state", xm), box("state_increment", vector<double>(xm - xm_prev)),
                        box("reference", sc.reference), box("u_prev", sc.u_prev)};
  const auto& l = sc.problem.limits;
  for (Eigen::Index j = 0; j < sc.u_prev.size(); ++j) {
    const std::string f = "envelope.u_prev";
    if (l.u_min && env.u_prev.min(j) < (*l.u_min)(j))
      rd.fail(f + ".min[" + std::to_string(j) + "]",
              "expected at least constraints.u_min[" + std::to_string(j) + "] = " +
                  std::to_string((*l.u_min)(j)) + ", found " + std::to_string(env.u_prev.min(j)));
    if (l.u_max && env.u_prev.max(j) > (*l.u_max)(j))
      rd.fail(f + ".max[" + std::to_string(j) + "]",
              "expected at most constraints.u_max[" + std::to_string(j) + "] = " +
                  std::to_string((*l.u_max)(j)) + ", found " + std::to_string(env.u_prev.max(j)));
  }
  sc.envelope = std::move(env);
}

/// splitmix64: a 64-bit mix used to derive a generator seed from (seed, index).
std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31U);
}

} // namespace

scenario parse_scenario(const std::string& text, const std::string& file) {
  const reader rd(file);
  json doc;
  // the keys on the way to where the parser is, so that an error can name its field
  std::vector<std::string> keys;
  const json::parser_callback_t track = [&keys](int depth, json::parse_event_t event,
                                                json& parsed) {
    if (event == json::parse_event_t::key) {
      keys.resize(static_cast<std::size_t>(std::max(depth, 1)));
      keys[static_cast<std::size_t>(depth - 1)] = printable(parsed.get<std::string>());
    } else if (event == json::parse_event_t::object_end) {
      keys.resize(static_cast<std::size_t>(std::max(depth, 0)));
    }
    return true;
  };
  if (const auto repeated = repeated_json_key(text))
    rd.fail(*repeated, std::string("expected ") + repeated_key_expected);
  try {
    doc = json::parse(text, track);
  } catch (const json::exception& e) { // a syntax error, or a number beyond double's range
    std::string what = e.what();
    const auto pos = what.find("] ");
    std::string field;
    for (const auto& k : keys) field += (field.empty() ? "" : ".") + k;
    rd.fail(field.empty() ? "(document)" : field,
            "valid JSON with numbers within double's range; " +
                (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
  if (!doc.is_object()) rd.fail("(document)", "a JSON object at the top level");
  scenario sc;
  sc.file = file;
  rd.known_keys(doc, "",
                {"qmpc_scenario", "name", "description", "model", "horizon", "weights",
                 "constraints", "solver", "options", "state", "reference", "simulation",
                 "envelope"},
                sc.warnings);
  if (!doc.contains("qmpc_scenario")) rd.fail("qmpc_scenario", "missing (expected 1)");
  if (rd.integer(doc["qmpc_scenario"], "qmpc_scenario", 1, 1000) != 1)
    rd.fail("qmpc_scenario", "expected 1 (the only version this program reads)");
  if (doc.contains("name")) {
    if (!doc["name"].is_string()) rd.fail("name", "expected a string");
    sc.name = doc["name"].get<std::string>();
  }
  if (doc.contains("description")) {
    if (!doc["description"].is_string()) rd.fail("description", "expected a string");
    sc.description = doc["description"].get<std::string>();
  }

  // model
  const json& model = rd.object(doc, "model", "model");
  rd.known_keys(model, "model", {"A", "B", "C", "continuous", "sample_time"}, sc.warnings);
  require_keys(rd, model, "model", {"A", "B", "C"});
  mpc_problem& pb = sc.problem;
  pb.model = read_model(rd, model, "model");
  if (model.contains("continuous")) {
    if (!model["continuous"].is_boolean()) rd.fail("model.continuous", "expected true or false");
    sc.continuous = model["continuous"].get<bool>();
  }
  if (model.contains("sample_time")) {
    sc.sample_time = rd.number(model["sample_time"], "model.sample_time");
    if (!(sc.sample_time > 0)) rd.fail("model.sample_time", "expected a positive number (s)");
  } else if (sc.continuous) {
    rd.fail("model.sample_time", "missing (a continuous model needs it for the ZOH)");
  }
  if (sc.continuous) pb.model = discretize_zoh(pb.model, sc.sample_time);
  const Eigen::Index n = pb.model.states();
  const Eigen::Index p = pb.model.inputs();
  const Eigen::Index q = pb.model.outputs();

  // horizon
  const json& horizon = rd.object(doc, "horizon", "horizon");
  rd.known_keys(horizon, "horizon", {"prediction", "control"}, sc.warnings);
  require_keys(rd, horizon, "horizon", {"prediction", "control"});
  pb.prediction_horizon = rd.integer(horizon["prediction"], "horizon.prediction", 1,
                                     scenario_limits::max_prediction_horizon);
  pb.control_horizon =
      rd.integer(horizon["control"], "horizon.control", 1, scenario_limits::max_control_horizon);
  if (pb.control_horizon > pb.prediction_horizon)
    rd.fail("horizon.control",
            "expected at most horizon.prediction = " + std::to_string(pb.prediction_horizon) +
                ", found " + std::to_string(pb.control_horizon));
  if (pb.control_horizon * p > scenario_limits::max_variables)
    rd.fail("horizon.control", "N_c p = " + std::to_string(pb.control_horizon * p) +
                                   " exceeds the limit of " +
                                   std::to_string(scenario_limits::max_variables) + " variables");

  // weights
  const json& weights = rd.object(doc, "weights", "weights");
  rd.known_keys(weights, "weights", {"input_rate", "output"}, sc.warnings);
  require_keys(rd, weights, "weights", {"input_rate"});
  pb.input_rate_weight = rd.numbers(weights["input_rate"], "weights.input_rate", p, true);
  if (weights.contains("output"))
    pb.output_weight = rd.numbers(weights["output"], "weights.output", q, true);

  // constraints
  if (doc.contains("constraints")) {
    const json& c = rd.object(doc, "constraints", "constraints");
    rd.known_keys(c, "constraints", {"u_min", "u_max", "du_min", "du_max", "y_min", "y_max"},
                  sc.warnings);
    const auto opt = [&](const char* key, Eigen::Index size) -> std::optional<vector<double>> {
      if (!c.contains(key)) return std::nullopt;
      return rd.numbers(c[key], std::string("constraints.") + key, size, true);
    };
    pb.limits.u_min = opt("u_min", p);
    pb.limits.u_max = opt("u_max", p);
    pb.limits.du_min = opt("du_min", p);
    pb.limits.du_max = opt("du_max", p);
    pb.limits.y_min = opt("y_min", q);
    pb.limits.y_max = opt("y_max", q);
    const long long rows = constraint_row_count(pb);
    if (rows > scenario_limits::max_constraint_rows)
      rd.fail("constraints", std::to_string(rows) + " constraint rows exceed the limit of " +
                                 std::to_string(scenario_limits::max_constraint_rows));
  }

  // solver and options
  if (doc.contains("solver")) {
    const json& s = rd.object(doc, "solver", "solver");
    rd.known_keys(s, "solver",
                  {"max_sweeps", "tolerance", "dual_update", "relaxation", "stop", "kkt_tolerance",
                   "two_sided", "polish_rounds"},
                  sc.warnings);
    if (s.contains("max_sweeps"))
      pb.solver.max_sweeps = rd.integer(s["max_sweeps"], "solver.max_sweeps", 1, 10000000);
    if (s.contains("tolerance")) {
      pb.solver.tolerance = rd.number(s["tolerance"], "solver.tolerance");
      if (!(pb.solver.tolerance > 0)) rd.fail("solver.tolerance", "expected a positive number");
    }
    if (s.contains("relaxation")) {
      pb.solver.relaxation = rd.number(s["relaxation"], "solver.relaxation");
      if (!(pb.solver.relaxation > 0 && pb.solver.relaxation < 2))
        rd.fail("solver.relaxation", "expected a number between 0 and 2 (1: the seed's sweep)");
    }
    if (s.contains("stop"))
      pb.solver.stop =
          rd.choice(s["stop"], "solver.stop", stop_rule::dlambda, stop_rule::kkt, " (the seed)");
    if (s.contains("kkt_tolerance")) {
      pb.solver.kkt_tolerance = rd.number(s["kkt_tolerance"], "solver.kkt_tolerance");
      if (!(pb.solver.kkt_tolerance > 0))
        rd.fail("solver.kkt_tolerance", "expected a positive number");
    }
    if (s.contains("dual_update"))
      pb.solver.update = rd.choice(s["dual_update"], "solver.dual_update", dual_update::incremental,
                                   dual_update::full);
    if (s.contains("two_sided")) {
      if (!s["two_sided"].is_boolean()) rd.fail("solver.two_sided", "expected true or false");
      pb.solver.two_sided = s["two_sided"].get<bool>();
      if (pb.solver.two_sided && pb.solver.relaxation != 1)
        rd.fail("solver.two_sided", solver_settings::two_sided_with_relaxation);
    }
    if (s.contains("polish_rounds"))
      pb.solver.polish_rounds = rd.integer(s["polish_rounds"], "solver.polish_rounds", 0, 100);
  }
  if (doc.contains("options")) {
    const json& o = rd.object(doc, "options", "options");
    rd.known_keys(o, "options", {"warm_start", "project_applied_move", "shift_warm_start"},
                  sc.warnings);
    const auto flag = [&](const char* key, bool& out) {
      if (!o.contains(key)) return;
      if (!o[key].is_boolean()) rd.fail(std::string("options.") + key, "expected true or false");
      out = o[key].get<bool>();
    };
    flag("warm_start", pb.options.warm_start);
    flag("shift_warm_start", pb.options.shift_warm_start);
    flag("project_applied_move", pb.options.project_applied_move);
  }

  // the setup checks of the core, reported against the file
  try {
    validate(pb);
  } catch (const setup_error& e) {
    std::string why = e.what();
    rd.fail(e.quantity(), why.substr(why.find(": ") + 2));
  }
  try {
    require_controllable(pb.model);
  } catch (const setup_error& e) {
    std::string why = e.what();
    rd.fail("model", why.substr(why.find(": ") + 2));
  }

  // state
  const json& st = rd.object(doc, "state", "state");
  rd.known_keys(st, "state", {"xm", "xm_prev", "u_prev", "dxm", "y"}, sc.warnings);
  require_keys(rd, st, "state", {"u_prev"});
  sc.u_prev = rd.numbers(st["u_prev"], "state.u_prev", p, false);
  if (st.contains("xm")) {
    if (st.contains("dxm") || st.contains("y"))
      rd.fail("state", "expected either {xm, xm_prev, u_prev} or {dxm, y, u_prev}, not both");
    sc.xm = rd.numbers(st["xm"], "state.xm", n, false);
    sc.xm_prev = st.contains("xm_prev") ? rd.numbers(st["xm_prev"], "state.xm_prev", n, false)
                                        : *sc.xm; // at rest
    sc.x = augmented_state<double>(pb.model, *sc.xm, *sc.xm_prev);
  } else if (st.contains("dxm") && st.contains("y")) {
    sc.x = vector<double>(n + q);
    sc.x.head(n) = rd.numbers(st["dxm"], "state.dxm", n, false);
    sc.x.tail(q) = rd.numbers(st["y"], "state.y", q, false);
  } else {
    rd.fail("state", "expected {xm, xm_prev, u_prev} or {dxm, y, u_prev}");
  }
  for (Eigen::Index j = 0; j < p; ++j) {
    const std::string f = "state.u_prev[" + std::to_string(j) + "]";
    if (pb.limits.u_min && sc.u_prev(j) < (*pb.limits.u_min)(j))
      rd.fail(f, "expected at least constraints.u_min[" + std::to_string(j) +
                     "] = " + std::to_string((*pb.limits.u_min)(j)) + ", found " +
                     std::to_string(sc.u_prev(j)));
    if (pb.limits.u_max && sc.u_prev(j) > (*pb.limits.u_max)(j))
      rd.fail(f, "expected at most constraints.u_max[" + std::to_string(j) +
                     "] = " + std::to_string((*pb.limits.u_max)(j)) + ", found " +
                     std::to_string(sc.u_prev(j)));
  }
  if (!doc.contains("reference"))
    rd.fail("reference", "missing (expected " + std::to_string(q) + " numbers, one per output)");
  sc.reference = rd.numbers(doc["reference"], "reference", q, true);

  // simulation
  if (doc.contains("simulation")) read_simulation(rd, doc, sc);

  // envelope
  if (doc.contains("envelope")) read_envelope(rd, doc, sc);
  return sc;
}

namespace {
std::pair<vector<double>, vector<double>> initial_plant_state(const scenario& sc) {
  const closed_loop_setup setup = closed_loop_from(sc, 0);
  return {setup.xm0, setup.xm_prev};
}
} // namespace

scenario draw_from_envelope(const scenario& sc, std::uint64_t seed, std::uint64_t index) {
  if (!sc.envelope) throw scenario_error(sc.file, "envelope", "an envelope to draw samples from");
  // std::mt19937_64's output is fixed by the standard; the mapping to [0, 1) is written out
  // (the standard distributions may differ between libraries)
  std::mt19937_64 gen(mix64(mix64(seed) ^ index));
  const auto draw = [&gen](const scenario_box& b) {
    vector<double> v(b.min.size());
    for (Eigen::Index j = 0; j < v.size(); ++j) {
      const double u = static_cast<double>(gen() >> 11U) * 0x1p-53;
      v(j) = b.min(j) == b.max(j) ? b.min(j) : b.min(j) + u * (b.max(j) - b.min(j));
    }
    return v;
  };
  const scenario_envelope& e = *sc.envelope;
  const plant_model& m = sc.problem.model;
  // every box whole (the reader fills a box it was not given with the scenario's own values; a
  // scenario built in code must do the same)
  for (const auto& [box, field, size] :
       {std::tuple{&e.state, "envelope.state", m.states()},
        std::tuple{&e.state_increment, "envelope.state_increment", m.states()},
        std::tuple{&e.reference, "envelope.reference", m.outputs()},
        std::tuple{&e.u_prev, "envelope.u_prev", m.inputs()}})
    if (box->min.size() != size || box->max.size() != size)
      throw scenario_error(sc.file, field,
                           "expected min and max of " + std::to_string(size) +
                               " entries each, found " + std::to_string(box->min.size()) + " and " +
                               std::to_string(box->max.size()));
  scenario out = sc;
  const vector<double> xm = draw(e.state);
  const vector<double> dxm = draw(e.state_increment);
  out.xm = xm;
  out.xm_prev = vector<double>(xm - dxm);
  out.x = augmented_state<double>(sc.problem.model, *out.xm, *out.xm_prev);
  out.reference = draw(e.reference);
  out.u_prev = draw(e.u_prev);
  return out;
}

closed_loop_setup closed_loop_from(const scenario& sc, int steps) {
  closed_loop_setup setup;
  const plant_model& m = sc.problem.model;
  if (sc.xm) {
    setup.xm0 = *sc.xm;
    setup.xm_prev = sc.xm_prev ? *sc.xm_prev : *sc.xm;
  } else {
    const vector<double> y = sc.x.tail(m.outputs());
    const vector<double> xm = m.Cm.completeOrthogonalDecomposition().solve(y);
    if ((m.Cm * xm - y).lpNorm<Eigen::Infinity>() > 1e-12 * (1.0 + y.lpNorm<Eigen::Infinity>()))
      throw scenario_error(sc.file, "state",
                           "{xm, xm_prev, u_prev} for a closed-loop run: no plant state "
                           "reproduces the given y");
    setup.xm0 = xm;
    setup.xm_prev = xm - sc.x.head(m.states());
  }
  setup.u_prev = sc.u_prev;
  setup.reference = sc.reference;
  setup.steps = steps;
  setup.plant = sc.plant;
  return setup;
}

namespace {

/// A SAX pass that stops at the first key an object repeats (see repeated_json_key).
class repeated_key_finder final : public nlohmann::json_sax<json> {
public:
  std::optional<std::string> found;

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    value();
    open_.push_back({true, {}, {}, 0});
    return true;
  }
  bool key(string_t& k) override {
    level& top = open_.back();
    top.key = k;
    if (top.keys.insert(k).second) return true;
    found = path();
    return false; // stops the pass
  }
  bool end_object() override {
    open_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    value();
    open_.push_back({false, {}, {}, 0});
    return true;
  }
  bool end_array() override {
    open_.pop_back();
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

private:
  struct level {
    bool object;
    std::set<std::string> keys; // an object's keys so far
    std::string key;            // an object's current key
    std::size_t next;           // an array's next index
  };
  std::vector<level> open_;

  /// A value starts: in an array, it is the next element.
  bool value() {
    if (!open_.empty() && !open_.back().object) ++open_.back().next;
    return true;
  }
  [[nodiscard]] std::string path() const {
    std::string p;
    for (const level& l : open_)
      p += l.object ? (p.empty() ? "" : ".") + printable(l.key)
                    : "[" + std::to_string(l.next - 1) + "]";
    return p;
  }
};

} // namespace

std::optional<std::string> repeated_json_key(const std::string& text) {
  repeated_key_finder finder;
  json::sax_parse(text, &finder);
  return finder.found;
}

std::string read_input_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw input_refusal("a file, found a directory", EISDIR);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int e = errno;
    throw input_refusal(std::string("a readable file (") + std::strerror(e) + ")", e);
  }
  std::string text;
  std::array<char, 1U << 16U> chunk{};
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_input_bytes)
      throw input_refusal("at most " + std::to_string(max_input_bytes >> 20U) + " MiB of JSON",
                          EFBIG);
  }
  if (in.bad()) throw input_refusal("a readable file", EIO);
  return text;
}

std::string read_scenario_text(const std::string& path) {
  try {
    return read_input_file(path);
  } catch (const input_refusal& r) {
    throw scenario_error(path, "(file)", std::string("expected ") + r.what());
  }
}

scenario load_scenario(const std::string& path) {
  return parse_scenario(read_scenario_text(path), path);
}

} // namespace qmpc
