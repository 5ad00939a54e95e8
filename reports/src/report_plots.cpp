// The report's plots: Vega-Lite specifications built from report.json, drawn by index.html.

#include "report_internal.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace qmpc::reports::detail {
namespace {

using doc::plot;

json base_spec(const std::string& title, const json& values) {
  return {{"$schema", "https://vega.github.io/schema/vega-lite/v5.json"},
          {"title", title},
          {"data", {{"values", values}}},
          {"config", {{"view", {{"stroke", nullptr}}}, {"font", "sans-serif"}}}};
}

/// Closed-loop trajectories of one signal (y, u or du) in every representation and the
/// reference loop, with the set-point or the limits, one panel per channel.
/// Lines of `value` (log scale) against `x`, one panel per value of the field `panel`, one line
/// per "series" when `by_series`.
plot log_line_panels(const std::string& title, const json& values, const std::string& panel,
                     const std::pair<std::string, std::string>& x, const std::string& y_title,
                     bool by_series) {
  json encoding = {{"x", {{"field", x.first}, {"type", "quantitative"}, {"title", x.second}}},
                   {"y",
                    {{"field", "value"},
                     {"type", "quantitative"},
                     {"scale", {{"type", "log"}}},
                     {"title", y_title.empty() ? json(nullptr) : json(y_title)}}},
                   {"tooltip", {{{"field", x.first}}, {{"field", "value"}, {"format", ".3e"}}}}};
  if (by_series) {
    encoding["color"] = {{"field", "series"}, {"type", "nominal"}, {"title", nullptr}};
    encoding["tooltip"].push_back({{"field", "series"}});
  }
  json spec = base_spec(title, values);
  spec["facet"] = {{"row", {{"field", panel}, {"type", "nominal"}, {"title", nullptr}}}};
  spec["resolve"] = {{"scale", {{"y", "independent"}}}};
  spec["spec"] = {{"width", 720},
                  {"height", 180},
                  {"mark", {{"type", "line"}, {"point", true}}},
                  {"encoding", encoding}};
  return {title, spec};
}

} // namespace

plot trajectory_plot(const json& sc, const std::string& signal) {
  const json& nom = sc.at("nominal");
  const json& pb = sc.at("problem");
  json values = json::array();
  const auto add = [&](const std::string& series, const std::string& kind, int k,
                       std::size_t channel, const json& v) {
    if (!v.is_number()) return;
    values.push_back({{"k", k},
                      {"series", series},
                      {"kind", kind},
                      {"channel", fmt::format("{}{}", signal, channel + 1)},
                      {"value", v}});
  };
  const json& ref = nom.at("reference");
  int steps = 0;
  for (const json& r : nom.at("representations")) {
    for (const json& st : r.at("per_step")) {
      const int k = st.at("k").get<int>();
      steps = std::max(steps, k + 1);
      for (std::size_t i = 0; i < st.at(signal).size(); ++i)
        add(r.at("scalar").get<std::string>(), "representation", k, i, st.at(signal)[i]);
    }
  }
  if (signal != "du") {
    const json& rl = ref.at(signal);
    for (std::size_t k = 0; k < rl.size(); ++k)
      for (std::size_t i = 0; i < rl[k].size(); ++i)
        add("reference (50 digits)", "reference", static_cast<int>(k), i, rl[k][i]);
  }
  const json& lim = pb.at("constraints");
  const auto line = [&](const std::string& label, const json& vec) {
    if (!vec.is_array()) return;
    for (std::size_t i = 0; i < vec.size(); ++i)
      for (const int k : {0, std::max(steps - 1, 0)}) add(label, "limit", k, i, vec[i]);
  };
  std::string title;
  if (signal == "y") {
    title = "Outputs y against the set-point";
    line("set-point", pb.at("reference"));
    line("y_min", lim.at("y_min"));
    line("y_max", lim.at("y_max"));
  } else if (signal == "u") {
    title = "Inputs u against their limits";
    line("u_min", lim.at("u_min"));
    line("u_max", lim.at("u_max"));
  } else {
    title = "Moves du against the rate limits";
    line("du_min", lim.at("du_min"));
    line("du_max", lim.at("du_max"));
  }
  json spec = base_spec(title, values);
  spec["facet"] = {{"row", {{"field", "channel"}, {"type", "nominal"}, {"title", nullptr}}}};
  spec["resolve"] = {{"scale", {{"y", "independent"}}}};
  spec["spec"] = {
      {"width", 720},
      {"height", 160},
      {"mark", {{"type", "line"}, {"interpolate", signal == "y" ? "linear" : "step-after"}}},
      {"encoding",
       {{"x", {{"field", "k"}, {"type", "quantitative"}, {"title", "step k"}}},
        {"y", {{"field", "value"}, {"type", "quantitative"}, {"title", signal}}},
        {"color", {{"field", "series"}, {"type", "nominal"}, {"title", nullptr}}},
        {"strokeDash",
         {{"field", "kind"},
          {"type", "nominal"},
          {"title", nullptr},
          {"scale",
           {{"domain", {"representation", "reference", "limit"}},
            {"range", json::array({json::array(), {6, 3}, {2, 2}})}}}}},
        {"tooltip",
         {{{"field", "series"}}, {{"field", "k"}}, {{"field", "value"}, {"format", ".4g"}}}}}}};
  return {title, spec};
}

plot divergence_plot(const json& sc) {
  const json& nom = sc.at("nominal");
  const json& ru = nom.at("reference").at("u");
  json values = json::array();
  for (const json& r : nom.at("representations")) {
    for (const json& st : r.at("per_step")) {
      const auto k = st.at("k").get<std::size_t>();
      if (k >= ru.size()) continue;
      double worst = 0;
      for (std::size_t i = 0; i < st.at("u").size(); ++i)
        worst = std::max(worst, std::fabs(st.at("u")[i].get<double>() - ru[k][i].get<double>()));
      const double same_qp = st.at("divergence_dU").get<double>();
      if (worst > 0)
        values.push_back({{"k", k},
                          {"series", r.at("scalar")},
                          {"what", "closed loop: |u - u_ref|"},
                          {"value", worst}});
      if (same_qp > 0)
        values.push_back({{"k", k},
                          {"series", r.at("scalar")},
                          {"what", "same QP: |dU - dU_ref|"},
                          {"value", same_qp}});
    }
  }
  return log_line_panels("Divergence from the 50-digit reference (log scale; exact agreement "
                         "not drawn)",
                         values, "what", {"k", "step k"}, "max abs difference", true);
}

plot sweeps_plot(const json& sc) {
  const json& nom = sc.at("nominal");
  json values = json::array();
  for (const json& r : nom.at("representations"))
    for (const json& st : r.at("per_step"))
      values.push_back(
          {{"k", st.at("k")}, {"series", r.at("scalar")}, {"sweeps", st.at("sweeps")}});
  const std::string title = "Hildreth sweeps per step (dashed: the budget)";
  json spec = base_spec(title, json::array());
  spec.erase("data");
  spec["layer"] = {
      {{"data", {{"values", values}}},
       {"mark", {{"type", "line"}, {"interpolate", "step-after"}}},
       {"encoding",
        {{"x", {{"field", "k"}, {"type", "quantitative"}, {"title", "step k"}}},
         {"y", {{"field", "sweeps"}, {"type", "quantitative"}, {"title", "sweeps"}}},
         {"color", {{"field", "series"}, {"type", "nominal"}, {"title", nullptr}}},
         {"tooltip", {{{"field", "series"}}, {{"field", "k"}}, {{"field", "sweeps"}}}}}}},
      {{"data", {{"values", json::array({{{"budget", nom.at("max_sweeps")}}})}}},
       {"mark", {{"type", "rule"}, {"strokeDash", {6, 3}}, {"color", "#b00"}}},
       {"encoding", {{"y", {{"field", "budget"}, {"type", "quantitative"}}}}}}};
  spec["width"] = 720;
  spec["height"] = 200;
  return {title, spec};
}

plot kkt_plot(const json& sc) {
  const json& nom = sc.at("nominal");
  json values = json::array();
  constexpr double floor_value = 1e-20;
  for (const json& r : nom.at("representations"))
    for (const json& st : r.at("per_step"))
      for (const char* kind : {"stationarity", "primal_violation", "complementarity"}) {
        const double v = std::max(st.at("kkt").at(kind).get<double>(), floor_value);
        values.push_back(
            {{"series", r.at("scalar")}, {"residual", kind}, {"log10", std::log10(v)}});
      }
  const std::string title = "KKT residuals of the applied solutions on the exact QP (log10; "
                            "values below 1e-20 counted at -20)";
  json spec = base_spec(title, values);
  spec["facet"] = {{"column", {{"field", "residual"}, {"type", "nominal"}, {"title", nullptr}}}};
  spec["spec"] = {{"width", 220},
                  {"height", 180},
                  {"mark", {{"type", "bar"}, {"opacity", 0.6}}},
                  {"encoding",
                   {{"x",
                     {{"field", "log10"},
                      {"type", "quantitative"},
                      {"bin", {{"maxbins", 30}}},
                      {"title", "log10 residual"}}},
                    {"y",
                     {{"aggregate", "count"},
                      {"type", "quantitative"},
                      {"stack", nullptr},
                      {"title", "steps"}}},
                    {"color", {{"field", "series"}, {"type", "nominal"}, {"title", nullptr}}}}}};
  return {title, spec};
}

plot precision_plot(const json& sc) {
  json values = json::array();
  for (const json& e : sc.at("precision_sweep")) {
    if (!e.at("fits").get<bool>()) continue;
    const double div = e.at("closed_loop_divergence_u").at("relative_to_range").get<double>();
    if (div > 0)
      values.push_back({{"F", e.at("fraction_bits")},
                        {"metric", "closed-loop u divergence (of range)"},
                        {"value", div}});
    const double vio = e.at("worst_du_violation_fraction").get<double>();
    if (vio > 0)
      values.push_back({{"F", e.at("fraction_bits")},
                        {"metric", "worst du violation (x limit)"},
                        {"value", vio}});
  }
  const std::string word = sc.at("precision_sweep").empty()
                               ? std::string("?")
                               : integer(sc.at("precision_sweep")[0].at("word_bits"));
  return log_line_panels("Precision sweep: " + word +
                             "-bit Q formats against fraction bits F (log scale)",
                         values, "metric", {"F", "fraction bits F"}, "", false);
}

plot monte_carlo_plot(const json& sc) {
  json values = json::array();
  for (const json& s : sc.at("monte_carlo").at("per_sample"))
    for (const json& r : s.at("representations"))
      values.push_back({{"sample", s.at("index")},
                        {"series", r.at("scalar")},
                        {"violation", r.at("worst_du_violation_fraction")},
                        {"verdict", r.at("verdict")}});
  const std::string title = "Monte Carlo: worst du violation per sample (x limit)";
  json spec = base_spec(title, values);
  spec["width"] = 720;
  spec["height"] = 200;
  spec["mark"] = {{"type", "tick"}, {"thickness", 2}};
  spec["encoding"] = {
      {"x",
       {{"field", "violation"},
        {"type", "quantitative"},
        {"title", "worst du violation (x limit)"}}},
      {"y", {{"field", "series"}, {"type", "nominal"}, {"title", nullptr}}},
      {"color",
       {{"field", "verdict"},
        {"type", "nominal"},
        {"scale", {{"domain", {"pass", "warn", "fail"}}, {"range", {"#2a7", "#d90", "#c22"}}}}}},
      {"tooltip",
       {{{"field", "sample"}},
        {{"field", "series"}},
        {{"field", "violation"}, {"format", ".3g"}}}}};
  return {title, spec};
}

} // namespace qmpc::reports::detail
