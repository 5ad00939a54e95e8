// The report's CSV files, every number as the shortest text that reads back exactly.

#include "report_internal.hpp"

#include <fmt/format.h>

namespace qmpc::reports::detail {
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

} // namespace

std::string trajectories_csv(const json& sc) {
  const json& nom = sc.at("nominal");
  const json& m = sc.at("problem").at("model");
  const auto q = m.at("outputs").get<std::size_t>();
  const auto p = m.at("inputs").get<std::size_t>();
  const double ts = m.at("sample_time").get<double>();
  std::string out = "representation,k,t";
  for (std::size_t i = 0; i < q; ++i) out += fmt::format(",y{}", i + 1);
  for (std::size_t j = 0; j < p; ++j) out += fmt::format(",u{}", j + 1);
  for (std::size_t j = 0; j < p; ++j) out += fmt::format(",du{}", j + 1);
  out += "\n";
  const auto row = [&](const std::string& rep, std::size_t k, const json& y, const json& u,
                       const json* du) {
    out += csv_field(rep) +
           fmt::format(",{},{}", k, ts > 0 ? json(static_cast<double>(k) * ts).dump() : "");
    for (std::size_t i = 0; i < q; ++i) out.append(",").append(exact(y[i]));
    for (std::size_t j = 0; j < p; ++j) out.append(",").append(exact(u[j]));
    for (std::size_t j = 0; j < p; ++j)
      out.append(",").append(du ? exact((*du)[j]) : std::string());
    out += "\n";
  };
  const json& ref = nom.at("reference");
  for (std::size_t k = 0; k < ref.at("y").size(); ++k)
    row("reference", k, ref.at("y")[k], ref.at("u")[k], nullptr);
  for (const json& r : nom.at("representations"))
    for (const json& st : r.at("per_step"))
      row(r.at("scalar").get<std::string>(), st.at("k").get<std::size_t>(), st.at("y"), st.at("u"),
          &st.at("du"));
  return out;
}

std::string steps_csv(const json& sc) {
  std::string out = "representation,k,status,sweeps,last_dlambda2,kkt_stationarity,"
                    "kkt_primal_violation,kkt_dual_violation,kkt_complementarity,"
                    "distance_to_optimum,objective_gap,du_violation,du_violation_fraction,"
                    "u_violation,u_violation_fraction,divergence_dU,divergence_lambda,"
                    "active_set_departure_sweep,active_rows,active_rows_optimum,fixed_events\n";
  for (const json& r : sc.at("nominal").at("representations"))
    for (const json& st : r.at("per_step")) {
      const json& k = st.at("kkt");
      out += csv_field(r.at("scalar").get<std::string>());
      out += "," + exact(st.at("k")) + "," + csv_field(st.at("status").get<std::string>());
      for (const json* v :
           {&st.at("sweeps"), &st.at("last_dlambda2"), &k.at("stationarity"),
            &k.at("primal_violation"), &k.at("dual_violation"), &k.at("complementarity"),
            &st.at("distance_to_optimum"), &st.at("objective_gap"), &st.at("du_violation"),
            &st.at("du_violation_fraction"), &st.at("u_violation"), &st.at("u_violation_fraction"),
            &st.at("divergence_dU"), &st.at("divergence_lambda"),
            &st.at("active_set_departure_sweep"), &st.at("active_rows"),
            &st.at("active_rows_optimum")})
        out.append(",").append(exact(*v));
      out.append(",").append(std::to_string(events_of(st.at("fixed_events")))).append("\n");
    }
  return out;
}

std::string sweep_csv(const json& sweep) {
  std::string out = "format,word_bits,fraction_bits,verdict,loop_u_divergence_relative,"
                    "loop_u_bits,worst_du_violation_fraction,worst_u_violation_fraction,"
                    "budget_hits,steps,fixed_events,least_headroom_bits\n";
  for (const json& e : sweep)
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n",
                       csv_field(e.at("scalar").get<std::string>()), exact(e.at("word_bits")),
                       exact(e.at("fraction_bits")), csv_field(e.at("verdict").get<std::string>()),
                       exact(e.at("closed_loop_divergence_u").at("relative_to_range")),
                       exact(e.at("closed_loop_divergence_u").at("bits")),
                       exact(e.at("worst_du_violation_fraction")),
                       exact(e.at("worst_u_violation_fraction")), exact(e.at("budget_hits")),
                       exact(e.at("steps")), exact(e.at("fixed_events")),
                       exact(e.at("least_headroom_bits")));
  return out;
}

std::string monte_carlo_csv(const json& mc) {
  std::string out = "sample,representation,verdict,worst_du_violation_fraction,"
                    "worst_u_violation_fraction,loop_u_divergence_relative,budget_hits,steps,"
                    "sweeps_max,fixed_events\n";
  for (const json& s : mc.at("per_sample"))
    for (const json& r : s.at("representations"))
      out += fmt::format(
          "{},{},{},{},{},{},{},{},{},{}\n", exact(s.at("index")),
          csv_field(r.at("scalar").get<std::string>()),
          csv_field(r.at("verdict").get<std::string>()), exact(r.at("worst_du_violation_fraction")),
          exact(r.at("worst_u_violation_fraction")),
          exact(r.at("closed_loop_divergence_u_relative")), exact(r.at("budget_hits")),
          exact(r.at("steps")), exact(r.at("sweeps_max")), exact(r.at("fixed_events")));
  return out;
}

} // namespace qmpc::reports::detail
