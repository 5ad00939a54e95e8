// Rendering report.json into the files people read: report.md, index.html (Vega-Lite plots,
// the library inlined, opens offline) and CSV files. Everything that comes from an input file
// is escaped.

#include <qmpc/reports/report.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#ifndef QMPC_PLOT_LIBRARY_DIR
#define QMPC_PLOT_LIBRARY_DIR ""
#endif

namespace qmpc::reports {
namespace {

using json = nlohmann::json;

/// A number for people: 3 significant digits; "-" when absent or not finite.
std::string num(const json& v, const char* spec = "{:.3g}") {
  if (!v.is_number()) return "-";
  const double d = v.get<double>();
  if (!std::isfinite(d)) return "-";
  return fmt::format(fmt::runtime(spec), d);
}

std::string integer(const json& v) { return v.is_number() ? v.dump() : "-"; }

/// A number for machines (CSV): the shortest text that reads back as the same double.
std::string exact(const json& v) {
  if (!v.is_number()) return "";
  return v.dump();
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

/// JSON inside <script type="application/json">: no '<', '>' or '&' can end the element.
std::string script_json(const json& j) {
  const std::string text = j.dump();
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
    case '<': out += "\\u003c"; break;
    case '>': out += "\\u003e"; break;
    case '&': out += "\\u0026"; break;
    default: out += c;
    }
  }
  return out;
}

/// A table in both forms: cells are plain text (escaped per form when rendered).
struct table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string caption; ///< plain text under the table
};

std::string markdown(const table& t) {
  std::string out = "|";
  for (const auto& h : t.header) out.append(" ").append(markdown_escape(h)).append(" |");
  out += "\n|";
  for (std::size_t i = 0; i < t.header.size(); ++i) out += i == 0 ? " :-- |" : " --: |";
  out += "\n";
  for (const auto& r : t.rows) {
    out += "|";
    for (const auto& c : r) out.append(" ").append(markdown_escape(c)).append(" |");
    out += "\n";
  }
  if (!t.caption.empty()) out += "\n" + markdown_escape(t.caption) + "\n";
  return out + "\n";
}

std::string html(const table& t) {
  std::string out = "<table>\n<thead><tr>";
  for (const auto& h : t.header) out += "<th>" + html_escape(h) + "</th>";
  out += "</tr></thead>\n<tbody>\n";
  for (const auto& r : t.rows) {
    out += "<tr>";
    for (std::size_t i = 0; i < r.size(); ++i) {
      const std::string cls =
          r[i] == "pass" || r[i] == "warn" || r[i] == "fail" ? " class=\"" + r[i] + "\"" : "";
      out += "<td" + cls + ">" + html_escape(r[i]) + "</td>";
    }
    out += "</tr>\n";
  }
  out += "</tbody></table>\n";
  if (!t.caption.empty()) out += "<p class=\"caption\">" + html_escape(t.caption) + "</p>\n";
  return out;
}

std::string vector_text(const json& v) {
  if (!v.is_array()) return "-";
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + num(v[i], "{:.4g}");
  return out + "]";
}

// ---- the content, shared by Markdown and HTML ------------------------------------------------

table setup_table(const json& sc) {
  const json& pb = sc.at("problem");
  const json& m = pb.at("model");
  const json& nom = sc.at("nominal");
  table t{{"quantity", "value"}, {}, ""};
  t.rows.push_back(
      {"model",
       fmt::format("{} states, {} inputs, {} outputs{}", integer(m.at("states")),
                   integer(m.at("inputs")), integer(m.at("outputs")),
                   m.at("given_in_continuous_time").get<bool>() ? ", discretised (zero-order hold)"
                                                                : "")});
  if (m.at("sample_time").get<double>() > 0)
    t.rows.push_back({"sample time", num(m.at("sample_time"), "{:g}") + " s"});
  if (m.at("states").get<int>() <= 8)
    for (const char* k : {"A", "B", "C"}) {
      std::string rows;
      for (const json& row : m.at(k)) rows += (rows.empty() ? "" : "; ") + vector_text(row);
      t.rows.push_back({std::string("model ") + k, "[" + rows + "]"});
    }
  t.rows.push_back({"horizons", "N_p = " + integer(pb.at("horizon").at("prediction")) +
                                    ", N_c = " + integer(pb.at("horizon").at("control"))});
  t.rows.push_back({"input-rate weight", vector_text(pb.at("weights").at("input_rate"))});
  if (!pb.at("weights").at("output").is_null())
    t.rows.push_back({"output weight", vector_text(pb.at("weights").at("output"))});
  for (const char* k : {"u_min", "u_max", "du_min", "du_max", "y_min", "y_max"})
    if (!pb.at("constraints").at(k).is_null())
      t.rows.push_back({k, vector_text(pb.at("constraints").at(k))});
  t.rows.push_back({"solver", "Hildreth, at most " + integer(pb.at("solver").at("max_sweeps")) +
                                  " sweeps, tolerance " +
                                  num(pb.at("solver").at("tolerance"), "{:g}")});
  std::string opts;
  for (const auto& o : pb.at("options_in_force"))
    opts += (opts.empty() ? "" : "; ") + o.get<std::string>();
  t.rows.push_back({"options in force", opts.empty() ? "none (the seed's settings)" : opts});
  t.rows.push_back({"reference (set-point)", vector_text(pb.at("reference"))});
  t.rows.push_back({"initial u(k-1)", vector_text(pb.at("initial").at("u_prev"))});
  if (!pb.at("initial").at("xm").is_null())
    t.rows.push_back({"initial plant state", vector_text(pb.at("initial").at("xm"))});
  t.rows.push_back({"run", nom.at("steps").get<int>() == 0
                               ? std::string("the single QP at the initial state")
                               : "closed loop, " + integer(nom.at("steps")) + " steps"});
  if (!pb.at("envelope").is_null()) {
    const json& e = pb.at("envelope");
    for (const char* k : {"state", "state_increment", "reference", "u_prev"})
      t.rows.push_back({std::string("envelope: ") + k,
                        vector_text(e.at(k).at("min")) + " .. " + vector_text(e.at(k).at("max"))});
  }
  if (pb.at("plant_differs_from_model").get<bool>())
    t.rows.push_back({"plant", "simulation.plant differs from the model"});
  return t;
}

std::string reference_sentence(const json& nom) {
  const json& ref = nom.at("reference");
  const json& sn = ref.at("sweeps_needed");
  std::string s = fmt::format(
      "Reference: the exact optimum of every QP, by an active-set method in 50 digits, certified "
      "by its KKT residuals (worst {}; certified). {} of {} steps of the reference loop are "
      "constrained. To bring the applied move within {:g}% of the smallest rate limit, Hildreth "
      "needs {} sweeps (median), {} (90th percentile), {} (worst) in 50 digits (measured); the "
      "budget is {}.",
      num(ref.at("kkt_certificate_worst"), "{:.1e}"), integer(ref.at("constrained_steps")),
      ref.at("y").size(), 100 * ref.at("accuracy_fraction_of_smallest_rate_limit").get<double>(),
      num(sn.at("p50"), "{:.0f}"), num(sn.at("p90"), "{:.0f}"), num(sn.at("max"), "{:.0f}"),
      integer(nom.at("max_sweeps")));
  if (ref.at("sweeps_needed_capped").get<int>() > 0)
    s += fmt::format(" On {} steps it did not get there within {} sweeps.",
                     integer(ref.at("sweeps_needed_capped")), integer(ref.at("sweep_cap")));
  return s;
}

std::string thresholds_sentence(const json& nom) {
  const json& th = nom.at("thresholds");
  return fmt::format(
      "Verdicts: fail when applied u departs from the reference loop by more than {:g}% of the u "
      "range, on fixed-point wraps or non-finite values, or when an applied move breaks a limit "
      "by more than {:g}% of it beyond what the same sweeps do in 50 digits; warn on budget "
      "hits, a limit broken by more than {:g}% of it, saturations, or a departure above {:g}%.",
      100 * th.at("fail_divergence_fraction_of_u_range").get<double>(),
      100 * th.at("fail_extra_violation_fraction_of_limit").get<double>(),
      100 * th.at("warn_violation_fraction_of_limit").get<double>(),
      100 * th.at("warn_divergence_fraction_of_u_range").get<double>());
}

std::uint64_t events_of(const json& e) {
  std::uint64_t n = 0;
  for (const auto& [k, v] : e.items()) n += v.get<std::uint64_t>();
  return n;
}

table summary_table(const json& nom) {
  table t{{"representation", "verdict", "worst du violation (x limit)",
           "worst u violation (x limit)", "budget hits", "sweeps p50 / max",
           "worst KKT primal / stationarity / complementarity",
           "closed-loop u divergence (of range / bits)", "fixed-point events"},
          {},
          "All measured: closed-loop simulation, each QP's residuals evaluated in 50 digits on "
          "the exact QP."};
  for (const json& r : nom.at("representations")) {
    const json& k = r.at("worst_kkt");
    const json& lu = r.at("closed_loop_divergence_u");
    const std::string du_row = r.at("worst_du_violation").at("row").get<std::string>();
    t.rows.push_back(
        {r.at("scalar").get<std::string>(), r.at("verdict").get<std::string>(),
         num(r.at("worst_du_violation").at("fraction_of_limit")) +
             (du_row.empty() ? "" : " (" + du_row + ")"),
         num(r.at("worst_u_violation").at("fraction_of_limit")),
         fmt::format("{} of {} ({:.0f}%)", integer(r.at("budget_hits")), integer(r.at("steps")),
                     100 * r.at("budget_hit_rate").get<double>()),
         num(r.at("sweeps").at("p50"), "{:.0f}") + " / " + num(r.at("sweeps").at("max"), "{:.0f}"),
         num(k.at("primal_violation"), "{:.2e}") + " / " + num(k.at("stationarity"), "{:.2e}") +
             " / " + num(k.at("complementarity"), "{:.2e}"),
         num(lu.at("relative_to_range"), "{:.2e}") + " / " + num(lu.at("bits"), "{:.1f}"),
         std::to_string(events_of(r.at("fixed_events")))});
  }
  return t;
}

std::vector<std::string> warnings_of(const json& sc) {
  std::vector<std::string> w;
  for (const auto& x : sc.at("warnings")) w.push_back("scenario file: " + x.get<std::string>());
  for (const json& r : sc.at("nominal").at("representations")) {
    const std::string name = r.at("scalar").get<std::string>();
    for (const auto& x : r.at("warnings")) w.push_back("in " + name + ": " + x.get<std::string>());
    for (const auto& x : r.at("reasons")) w.push_back("in " + name + ": " + x.get<std::string>());
  }
  return w;
}

table ranges_table(const json& nom) {
  table t{{"representation", "quantity", "min", "max", "format range", "headroom (bits)",
           "certified bound"},
          {},
          "Measured: the smallest and largest value each quantity took in the closed loop. "
          "Certified bounds come from range certificates, which this report does not yet hold."};
  for (const json& r : nom.at("representations")) {
    const json& f = r.at("format");
    const std::string range = f.at("lowest").is_null()
                                  ? std::string("unbounded")
                                  : num(f.at("lowest")) + " .. " + num(f.at("highest"));
    for (const json& q : r.at("ranges"))
      t.rows.push_back({r.at("scalar").get<std::string>(), q.at("quantity").get<std::string>(),
                        num(q.at("min")), num(q.at("max")), range,
                        q.at("headroom_bits").is_null() ? std::string("unbounded")
                                                        : num(q.at("headroom_bits"), "{:.1f}"),
                        "none (measured only)"});
  }
  return t;
}

table sweep_table(const json& sweep) {
  table t{{"format", "fraction bits F", "verdict", "closed-loop u divergence (of range)",
           "bits of agreement", "worst du violation (x limit)", "budget hits", "fixed-point events",
           "least headroom (bits)"},
          {},
          "Measured: the same scenario in 32-bit Q formats with increasing fraction bits."};
  for (const json& e : sweep) {
    if (!e.at("fits").get<bool>()) {
      t.rows.push_back({e.at("scalar").get<std::string>(), integer(e.at("fraction_bits")), "fail",
                        "the offline data does not fit", "-", "-", "-", "-", "-"});
      continue;
    }
    t.rows.push_back({e.at("scalar").get<std::string>(), integer(e.at("fraction_bits")),
                      e.at("verdict").get<std::string>(),
                      num(e.at("closed_loop_divergence_u").at("relative_to_range"), "{:.2e}"),
                      num(e.at("closed_loop_divergence_u").at("bits"), "{:.1f}"),
                      num(e.at("worst_du_violation_fraction")),
                      integer(e.at("budget_hits")) + " of " + integer(e.at("steps")),
                      integer(e.at("fixed_events")), num(e.at("least_headroom_bits"), "{:.1f}")});
  }
  return t;
}

/// Which F suffices, in words: the fewest fraction bits that keep the closed loop close to the
/// 50-digit loop without fixed-point events, and from where on the integer part is too short.
std::string sweep_conclusion(const json& sweep, const json& nom) {
  if (sweep.empty()) return "";
  const double warn = nom.at("thresholds").at("warn_divergence_fraction_of_u_range").get<double>();
  std::string fewest, most;
  for (const json& e : sweep) {
    if (!e.at("fits").get<bool>()) continue;
    const double rel = e.at("closed_loop_divergence_u").at("relative_to_range").get<double>();
    if (rel <= warn && e.at("fixed_events").get<std::uint64_t>() == 0) {
      if (fewest.empty())
        fewest = fmt::format("F = {} ({})", integer(e.at("fraction_bits")),
                             e.at("scalar").get<std::string>());
      most = fmt::format("F = {} ({})", integer(e.at("fraction_bits")),
                         e.at("scalar").get<std::string>());
    }
  }
  std::string out = fmt::format("Formats whose closed loop stays within {:g}% of the u range of "
                                "the 50-digit loop, with no fixed-point events: ",
                                100 * warn);
  if (fewest.empty()) return out + "none of the sweep.";
  out += fewest == most ? "only " + fewest + "." : "from " + fewest + " to " + most + ".";
  const json& last = sweep.back();
  if (!last.at("fits").get<bool>() || last.at("fixed_events").get<std::uint64_t>() > 0 ||
      last.at("verdict") == "fail")
    out += " With more fraction bits the integer part becomes too short (saturation, overflow "
           "or data that does not fit).";
  return out;
}

table monte_carlo_table(const json& mc) {
  table t{{"representation", "pass", "warn", "fail", "worst du violation p50 / p90 / max (x limit)",
           "u divergence p50 / p90 / max (of range)", "budget-hit rate", "fixed-point events",
           "worst sample"},
          {},
          fmt::format("Measured over {} samples drawn from the envelope (seed {}).",
                      integer(mc.at("samples")), mc.at("seed").dump())};
  for (const json& r : mc.at("summary")) {
    const json& d = r.at("worst_du_violation_fraction");
    const json& v = r.at("closed_loop_divergence_u_relative");
    t.rows.push_back({r.at("scalar").get<std::string>(), integer(r.at("pass")),
                      integer(r.at("warn")), integer(r.at("fail")),
                      num(d.at("p50")) + " / " + num(d.at("p90")) + " / " + num(d.at("max")),
                      num(v.at("p50"), "{:.1e}") + " / " + num(v.at("p90"), "{:.1e}") + " / " +
                          num(v.at("max"), "{:.1e}"),
                      fmt::format("{:.1f}%", 100 * r.at("budget_hit_rate").get<double>()),
                      integer(r.at("fixed_events")),
                      fmt::format("#{}", integer(r.at("worst_sample")))});
  }
  return t;
}

// ---- plots (Vega-Lite specifications) --------------------------------------------------------

struct plot {
  std::string title;
  json spec;
};

json base_spec(const std::string& title, const json& values) {
  return {{"$schema", "https://vega.github.io/schema/vega-lite/v5.json"},
          {"title", title},
          {"data", {{"values", values}}},
          {"config", {{"view", {{"stroke", nullptr}}}, {"font", "sans-serif"}}}};
}

/// Closed-loop trajectories of one signal (y, u or du) in every representation and the
/// reference loop, with the set-point or the limits, one panel per channel.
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
  return log_line_panels("Precision sweep: 32-bit Q formats against fraction bits F (log scale)",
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

// ---- the three forms ------------------------------------------------------------------------

std::string scenario_title(const json& sc) {
  const std::string name = sc.at("name").get<std::string>();
  return name.empty() ? sc.at("file").get<std::string>() : name;
}

std::string csv_prefix(std::size_t s) { return fmt::format("scenario-{}", s + 1); }

std::string render_markdown(const json& report) {
  std::string md = "# qmpc accuracy report\n\n";
  md += markdown_escape(report.at("generator").get<std::string>()) + ", report schema " +
        report.at("schema_version").dump() +
        ". Plots: [index.html](index.html); every number: [report.json](report.json).\n\n";
  md += "Each number is *measured* (closed-loop simulation, judged in 50 digits against the exact "
        "optimum) unless marked *certified*.\n\n";
  const json& scs = report.at("scenarios");
  for (std::size_t s = 0; s < scs.size(); ++s) {
    const json& sc = scs[s];
    const json& nom = sc.at("nominal");
    md += "## " + markdown_escape(scenario_title(sc)) + "\n\n";
    md += "File `" + markdown_escape(sc.at("file").get<std::string>()) + "` (fingerprint " +
          sc.at("fingerprint").get<std::string>() + ")";
    const std::string desc = sc.at("description").get<std::string>();
    md += desc.empty() ? ".\n\n" : ": " + markdown_escape(desc) + "\n\n";
    md += "### Set-up\n\n" + markdown(setup_table(sc));
    md += markdown_escape(reference_sentence(nom)) + "\n\n";
    md += "### Summary\n\n" + markdown(summary_table(nom));
    md += markdown_escape(thresholds_sentence(nom)) + "\n\n";
    const auto w = warnings_of(sc);
    if (!w.empty()) {
      md += "### Warnings\n\n";
      for (const auto& x : w) md += "- " + markdown_escape(x) + "\n";
      md += "\n";
    }
    md += "### Ranges\n\n" + markdown(ranges_table(nom));
    if (!sc.at("precision_sweep").empty()) {
      md += "### Precision sweep\n\n" + markdown(sweep_table(sc.at("precision_sweep")));
      md += markdown_escape(sweep_conclusion(sc.at("precision_sweep"), nom)) + "\n\n";
    }
    if (!sc.at("monte_carlo").is_null())
      md += "### Monte Carlo\n\n" + markdown(monte_carlo_table(sc.at("monte_carlo")));
    md +=
        "Data: `" + csv_prefix(s) + "-trajectories.csv`, `" + csv_prefix(s) + "-steps.csv`" +
        (sc.at("precision_sweep").empty() ? "" : ", `" + csv_prefix(s) + "-precision-sweep.csv`") +
        (sc.at("monte_carlo").is_null() ? "" : ", `" + csv_prefix(s) + "-monte-carlo.csv`") +
        ".\n\n";
  }
  return md;
}

constexpr const char* style = R"(
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f3f3f3; }
td:first-child, th:first-child { text-align: left; }
td.pass { background: #dfd; } td.warn { background: #fec; } td.fail { background: #fcc; }
.caption, .note { color: #555; font-size: 0.85em; }
.plot { margin: 1em 0; min-height: 50px; }
.plot-error { color: #b00; }
code { background: #f3f3f3; padding: 0 0.2em; }
)";

constexpr const char* plot_script = R"(
(function () {
  var containers = document.querySelectorAll('div.plot');
  var pending = containers.length;
  document.body.setAttribute('data-plots', String(pending));
  containers.forEach(function (el) {
    var spec = JSON.parse(document.getElementById(el.getAttribute('data-spec')).textContent);
    try {
      var view = new vega.View(vega.parse(vegaLite.compile(spec).spec),
                               { renderer: 'svg', container: el, hover: true });
      view.runAsync().then(function () {
        el.setAttribute('data-rendered', 'true');
        if (--pending === 0) document.body.setAttribute('data-plots-rendered', 'true');
      }, function (e) {
        el.innerHTML = '<p class="plot-error">This plot could not be drawn.</p>';
        console.error(e);
      });
    } catch (e) {
      el.innerHTML = '<p class="plot-error">This plot could not be drawn.</p>';
      console.error(e);
    }
  });
})();
)";

std::string render_html(const json& report, const std::string& plot_library) {
  std::string body;
  std::string specs;
  int n = 0;
  const auto add_plot = [&](const plot& p) {
    ++n;
    body += fmt::format("<div class=\"plot\" id=\"plot-{0}\" data-spec=\"spec-{0}\" "
                        "aria-label=\"{1}\"></div>\n",
                        n, html_escape(p.title));
    specs += fmt::format("<script type=\"application/json\" id=\"spec-{}\">{}</script>\n", n,
                         script_json(p.spec));
  };
  const json& scs = report.at("scenarios");
  body += "<nav><p>Scenarios: ";
  for (std::size_t s = 0; s < scs.size(); ++s)
    body += fmt::format("{}<a href=\"#scenario-{}\">{}</a>", s ? " · " : "", s + 1,
                        html_escape(scenario_title(scs[s])));
  body += "</p></nav>\n";
  for (std::size_t s = 0; s < scs.size(); ++s) {
    const json& sc = scs[s];
    const json& nom = sc.at("nominal");
    body += fmt::format("<section id=\"scenario-{}\">\n<h2>{}</h2>\n", s + 1,
                        html_escape(scenario_title(sc)));
    body += "<p>File <code>" + html_escape(sc.at("file").get<std::string>()) +
            "</code> (fingerprint " + html_escape(sc.at("fingerprint").get<std::string>()) + ")";
    const std::string desc = sc.at("description").get<std::string>();
    body += desc.empty() ? ".</p>\n" : ": " + html_escape(desc) + "</p>\n";
    body += "<h3>Set-up</h3>\n" + html(setup_table(sc));
    body += "<p>" + html_escape(reference_sentence(nom)) + "</p>\n";
    body += "<h3>Summary</h3>\n" + html(summary_table(nom));
    body += "<p class=\"note\">" + html_escape(thresholds_sentence(nom)) + "</p>\n";
    const auto w = warnings_of(sc);
    if (!w.empty()) {
      body += "<h3>Warnings</h3>\n<ul>\n";
      for (const auto& x : w) body += "<li>" + html_escape(x) + "</li>\n";
      body += "</ul>\n";
    }
    body += "<h3>Closed loop (measured)</h3>\n";
    add_plot(trajectory_plot(sc, "y"));
    add_plot(trajectory_plot(sc, "u"));
    add_plot(trajectory_plot(sc, "du"));
    add_plot(divergence_plot(sc));
    add_plot(sweeps_plot(sc));
    add_plot(kkt_plot(sc));
    body += "<h3>Ranges</h3>\n" + html(ranges_table(nom));
    if (!sc.at("precision_sweep").empty()) {
      body += "<h3>Precision sweep (measured)</h3>\n" + html(sweep_table(sc.at("precision_sweep")));
      body += "<p>" + html_escape(sweep_conclusion(sc.at("precision_sweep"), nom)) + "</p>\n";
      add_plot(precision_plot(sc));
    }
    if (!sc.at("monte_carlo").is_null()) {
      body += "<h3>Monte Carlo (measured)</h3>\n" + html(monte_carlo_table(sc.at("monte_carlo")));
      add_plot(monte_carlo_plot(sc));
    }
    body +=
        fmt::format("<p class=\"note\">Data: <a href=\"{0}-trajectories.csv\">trajectories</a>, "
                    "<a href=\"{0}-steps.csv\">per-step metrics</a>{1}{2}; every number: "
                    "<a href=\"report.json\">report.json</a>.</p>\n</section>\n",
                    csv_prefix(s),
                    sc.at("precision_sweep").empty()
                        ? ""
                        : fmt::format(", <a href=\"{}-precision-sweep.csv\">precision sweep</a>",
                                      csv_prefix(s)),
                    sc.at("monte_carlo").is_null()
                        ? ""
                        : fmt::format(", <a href=\"{}-monte-carlo.csv\">Monte-Carlo samples</a>",
                                      csv_prefix(s)));
  }
  // a library's own text could hold "</script"; it is split so that the element ends where meant
  std::string lib;
  lib.reserve(plot_library.size());
  for (std::size_t i = 0; i < plot_library.size(); ++i) {
    if (plot_library.compare(i, 8, "</script") == 0) {
      lib += "<\\/script";
      i += 7;
    } else {
      lib += plot_library[i];
    }
  }
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
         "<title>qmpc accuracy report</title>\n<style>" +
         std::string(style) + "</style>\n</head>\n<body>\n<h1>qmpc accuracy report</h1>\n<p>" +
         html_escape(report.at("generator").get<std::string>()) + ", report schema " +
         report.at("schema_version").dump() +
         ". Each number is <em>measured</em> (closed-loop simulation, judged in 50 digits against "
         "the exact optimum) unless marked <em>certified</em>. The summary tables are also in "
         "<a href=\"report.md\">report.md</a>.</p>\n" +
         body + specs + "<script>" + lib + "</script>\n<script>" + plot_script +
         "</script>\n</body>\n</html>\n";
}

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

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

} // namespace

namespace {
/// The HTML entity standing for `c`, or nullptr when `c` stands for itself.
const char* entity(char c, bool quotes) {
  switch (c) {
  case '&': return "&amp;";
  case '<': return "&lt;";
  case '>': return "&gt;";
  case '"': return quotes ? "&quot;" : nullptr;
  case '\'': return quotes ? "&#39;" : nullptr;
  default: return nullptr;
  }
}
} // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const char* e = entity(c, true);
    if (e != nullptr)
      out += e;
    else
      out += c;
  }
  return out;
}

std::string markdown_escape(const std::string& text) {
  constexpr std::string_view markup = "\\`*_[]|#!~";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const char* e = entity(c, false);
    if (c == '\n' || c == '\r') {
      out += ' ';
    } else if (markup.find(c) != std::string_view::npos) {
      out += '\\';
      out += c;
    } else if (e != nullptr) {
      out += e;
    } else {
      out += c;
    }
  }
  return out;
}

report_files render_report(const json& report, const std::string& plot_library) {
  report_files files;
  files.emplace_back("report.json", report_json_text(report));
  files.emplace_back("report.md", render_markdown(report));
  files.emplace_back("index.html", render_html(report, plot_library));
  const json& scs = report.at("scenarios");
  for (std::size_t s = 0; s < scs.size(); ++s) {
    files.emplace_back(csv_prefix(s) + "-trajectories.csv", trajectories_csv(scs[s]));
    files.emplace_back(csv_prefix(s) + "-steps.csv", steps_csv(scs[s]));
    if (!scs[s].at("precision_sweep").empty())
      files.emplace_back(csv_prefix(s) + "-precision-sweep.csv",
                         sweep_csv(scs[s].at("precision_sweep")));
    if (!scs[s].at("monte_carlo").is_null())
      files.emplace_back(csv_prefix(s) + "-monte-carlo.csv",
                         monte_carlo_csv(scs[s].at("monte_carlo")));
  }
  return files;
}

std::string load_plot_library(const std::string& dir) {
  std::string base = dir;
  if (base.empty()) {
    const char* env = std::getenv("QMPC_PLOT_LIBRARY_DIR");
    base = env != nullptr && *env != '\0' ? env : QMPC_PLOT_LIBRARY_DIR;
  }
  std::string lib;
  for (const char* file : {"vega/build/vega.min.js", "vega-lite/build/vega-lite.min.js"}) {
    const std::string path = base + "/" + file;
    const std::string text = read_file(path);
    if (text.empty())
      throw report_error(path + ": (plotting library): expected the Vega/Vega-Lite build; run "
                                "scripts/setup (npm ci) or set QMPC_PLOT_LIBRARY_DIR");
    lib += text + "\n";
  }
  return lib;
}

} // namespace qmpc::reports
