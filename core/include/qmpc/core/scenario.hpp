#pragma once
// Scenario files, version 1 (JSON): an MPC problem, the state at which to solve it and the
// closed-loop run to simulate. Validation errors name the file, the field and what was expected.
//
// { "qmpc_scenario": 1, "name": "...", "description": "...",
//   "model": { "A": [[...]], "B": [[...]], "C": [[...]], "continuous": false, "sample_time": 0.004
//   }, "horizon": { "prediction": 10, "control": 3 }, "weights": { "input_rate": [...] or a number,
//   "output": [...] or a number }, "constraints": { "u_min", "u_max", "du_min", "du_max", "y_min",
//   "y_max" (all optional) }, "solver": { "max_sweeps": 40, "tolerance": 1e-7 }, "options": {
//   "warm_start": false, "project_applied_move": false }, "state": { "xm", "xm_prev", "u_prev" } or
//   { "dxm", "y", "u_prev" }, "reference": [...], "simulation": { "steps": 100, "plant": { "A",
//   "B", "C" } }, "envelope": { "state", "state_increment", "reference", "u_prev": each
//   { "min": [...], "max": [...] } } }
//
// The envelope (optional; every box in it optional) is where Monte-Carlo runs draw their
// initial conditions: the plant state xm, its increment xm - xm_prev (default: at rest), the
// reference and u(k-1). A box left out stays at the scenario's own value.
//
// "solver" may also name "dual_update": "incremental" (the default: g = T lambda kept up to date,
// the same bits as "full" in fixed point) or "full" (every w from scratch); see step_options.hpp.
// Remedies beyond the seed, all off by default: "relaxation": omega in (0, 2) (projected SOR;
// 1 is the seed's sweep), "stop": "kkt" with "kkt_tolerance" (stop on optimality instead of
// ||dlambda||^2; default 1e-4, in the rows' own units), "two_sided": true (each pair of opposite
// rows, a lower and an upper limit of the same thing, updated together as one two-sided limit;
// not with a relaxation), "polish_rounds": 1 to 100 (after the sweeps, the KKT system solved on
// a guessed active set, at most that many rounds; the answer kept only when it is a KKT point
// within "kkt_tolerance"; 0, the default, is none); in "options", "shift_warm_start": true
// (with "warm_start") starts each row from the previous lambda of the same limit one move
// later: the horizon shifted by one sample.

#include <qmpc/core/problem.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace qmpc {

/// Largest sizes a scenario may ask for; larger ones are refused before anything is allocated.
struct scenario_limits {
  static constexpr int max_states = 64;
  static constexpr int max_inputs = 16;
  static constexpr int max_outputs = 16;
  static constexpr int max_prediction_horizon = 500;
  static constexpr int max_control_horizon = 100;
  static constexpr int max_variables = 400;        ///< N_c p
  static constexpr int max_constraint_rows = 4000; ///< m
  static constexpr int max_steps = 1000000;
};

/// A scenario that cannot be used: "FILE: FIELD: expected ...".
class scenario_error : public std::runtime_error {
public:
  scenario_error(std::string file, std::string field, const std::string& expected)
      : std::runtime_error(file + ": " + field + ": " + expected), file_(std::move(file)),
        field_(std::move(field)) {}
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] const std::string& field() const noexcept { return field_; }

private:
  std::string file_;
  std::string field_;
};

/// A box [min, max] per component.
struct scenario_box {
  vector<double> min, max;
};

/// Where Monte-Carlo runs draw initial conditions from.
struct scenario_envelope {
  scenario_box state;           ///< plant state xm
  scenario_box state_increment; ///< xm - xm_prev
  scenario_box reference;
  scenario_box u_prev;
};

struct scenario {
  std::string file;
  std::string name;
  std::string description;
  mpc_problem problem; ///< model discretised already when "continuous" was true
  bool continuous = false;
  double sample_time = 0;
  vector<double> x;                      ///< augmented state [dxm; y] at which to solve
  std::optional<vector<double>> xm;      ///< plant state, when given
  std::optional<vector<double>> xm_prev; ///< plant state one sample earlier, when given
  vector<double> u_prev;
  vector<double> reference;
  int steps = 100;                  ///< closed-loop length
  std::optional<plant_model> plant; ///< simulation.plant: the true plant if it differs
  std::optional<scenario_envelope> envelope;
  std::vector<std::string> warnings; ///< e.g. unknown fields, named
};

/// A scenario made in code (no file): the problem and the state at which to solve it. The
/// plant state, when given, makes closed-loop runs possible.
inline scenario make_scenario(const mpc_problem& pb, const vector<double>& x,
                              const vector<double>& u_prev, const vector<double>& r,
                              std::optional<vector<double>> xm = std::nullopt,
                              std::optional<vector<double>> xm_prev = std::nullopt) {
  scenario sc;
  sc.file = "(generated)";
  sc.problem = pb;
  sc.x = x;
  sc.u_prev = u_prev;
  sc.reference = r;
  sc.xm = std::move(xm);
  sc.xm_prev = std::move(xm_prev);
  return sc;
}

struct closed_loop_setup;

/// The closed-loop run a scenario describes, over `steps` samples. A state given as
/// {dxm, y} becomes the plant state xm = Cm^+ y (exact when Cm has full row rank) and
/// xm_prev = xm - dxm; throws scenario_error when no plant state reproduces y.
closed_loop_setup closed_loop_from(const scenario& sc, int steps);

/// Sample `index` of a Monte-Carlo run with `seed`: the scenario with its plant state, state
/// increment, reference and u(k-1) drawn uniformly from its envelope. The draw depends only on
/// (seed, index), so a run split into shards draws the same samples. Requires an envelope.
scenario draw_from_envelope(const scenario& sc, std::uint64_t seed, std::uint64_t index);

/// Parses and validates scenario text; `file` names it in messages.
scenario parse_scenario(const std::string& text, const std::string& file);

/// The largest input file qmpc reads (scenarios, baselines, configs, certificates, report parts).
inline constexpr std::size_t max_input_bytes = std::size_t{16} << 20U;

/// Why an input file was not read: what() is the end of an error message ("a readable file (No
/// such file or directory)", "a file, found a directory", "at most 16 MiB of JSON"), error() the
/// errno (ENOENT for a file that does not exist).
class input_refusal : public std::runtime_error {
public:
  input_refusal(const std::string& expected, int error)
      : std::runtime_error(expected), error_(error) {}
  [[nodiscard]] int error() const noexcept { return error_; }

private:
  int error_;
};

/// A whole input file, at most max_input_bytes; a FIFO or a device (/dev/zero) is read up to one
/// byte past the limit and no further. Throws input_refusal.
std::string read_input_file(const std::string& path);

/// The first key that appears twice in one object of a JSON text, as a field path ("model.A",
/// "scenarios[2].name"), or nothing (also for text that is not JSON, which the parse that
/// follows reports). A JSON parser keeps one of the two values without a word; every qmpc reader
/// refuses the file instead.
std::optional<std::string> repeated_json_key(const std::string& text);

/// What every reader expects in place of a repeated key (its message says "expected " this).
inline constexpr const char* repeated_key_expected =
    "the key once (it appears twice in its object, and only one of the two values would be "
    "read)";

/// Reads a scenario file's bytes (at most 16 MiB); throws scenario_error naming the file.
std::string read_scenario_text(const std::string& path);

/// Reads, parses and validates a scenario file.
scenario load_scenario(const std::string& path);

} // namespace qmpc
