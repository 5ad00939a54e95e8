// What the report says, once: the document model built from report.json, which Markdown and
// HTML then render (render.cpp).

#include "report_internal.hpp"

#include <qmpc/proofs/certify.hpp>
#include <qmpc/target/measure.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace qmpc::reports::detail {

/// A number for people: 3 significant digits; "-" when absent or not finite.
std::string num(const json& v, const char* spec) {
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

std::string vector_text(const json& v) {
  if (!v.is_array()) return "-";
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + num(v[i], "{:.4g}");
  return out + "]";
}

std::uint64_t events_of(const json& e) {
  std::uint64_t n = 0;
  for (const auto& [k, v] : e.items()) n += v.get<std::uint64_t>();
  return n;
}

std::string scenario_title(const json& sc) {
  const std::string name = sc.at("name").get<std::string>();
  return name.empty() ? sc.at("file").get<std::string>() : name;
}

std::string csv_prefix(std::size_t s) { return fmt::format("scenario-{}", s + 1); }

namespace {

doc::table setup_table(const json& sc) {
  const json& pb = sc.at("problem");
  const json& m = pb.at("model");
  const json& nom = sc.at("nominal");
  doc::table t{{"quantity", "value"}, {}, ""};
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
  if (ref.at("infeasible_steps").get<int>() > 0)
    s += fmt::format(" On {} steps the QP is infeasible: no move meets every limit, there is no "
                     "optimum to certify, and the distances there are to the active set's last "
                     "point.",
                     integer(ref.at("infeasible_steps")));
  return s;
}

/// The rules behind the verdicts, in the engine's own words.
std::string thresholds_sentence(const json& nom) {
  return "Verdicts: " + nom.at("rules_in_words").get<std::string>() + ".";
}

doc::table summary_table(const json& nom) {
  doc::table t{
      {"representation", "verdict", "worst du violation (x limit)", "worst u violation (x limit)",
       "budget hits", "sweeps p50 / max", "worst KKT primal / stationarity / complementarity",
       "closed-loop u divergence (of range / bits)", "fixed-point events"},
      {},
      "All measured: closed-loop simulation, each QP's residuals evaluated in 50 digits on "
      "the exact QP."};
  for (const json& r : nom.at("representations")) {
    if (!r.at("unfit").is_null()) { // nothing ran: no number would mean anything
      std::vector<std::string> row(t.header.size(), "-");
      row[0] = r.at("scalar").get<std::string>();
      row[1] = r.at("verdict").get<std::string>();
      row[2] =
          "the offline data does not fit (" + r.at("unfit").at("matrix").get<std::string>() + ")";
      t.rows.push_back(std::move(row));
      continue;
    }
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

/// The range certificate's verdict as a report part says it (part_shape.cpp admits only the
/// certificate's own words).
proofs::certificate_verdict certificate_status(const json& certificate) {
  const std::string word = certificate.at("status").get<std::string>();
  if (const auto v = proofs::parse_certificate_verdict(word)) return *v;
  throw std::invalid_argument("certificate.status: expected a certificate's verdict, found \"" +
                              word + "\"");
}

// "|v| <= B (R x the worst seen in the envelope)", or why there is no bound
std::string certified_cell(const json& representation, const json& range) {
  const json& c = representation.at("certificate");
  if (c.is_null()) return "none (measured only)";
  const proofs::certificate_verdict status = certificate_status(c);
  const json& b = range.at("certified_max_abs");
  if (b.is_null())
    return status == proofs::certificate_verdict::not_certifiable
               ? "none (" + c.at("first_failure").get<std::string>() + ")"
               : std::string("none (the dual bound does not close)");
  const json& seen = range.at("observed_in_envelope_max_abs");
  const std::string ratio = seen.is_null()
                                ? ""
                                : fmt::format(" ({:.3g}x the worst seen in the envelope)",
                                              b.get<double>() / seen.get<double>());
  // each bound assumes that nothing computed before it overflowed
  if (status != proofs::certificate_verdict::proven)
    return "|v| <= " + num(b, "{:.4g}") + " only if nothing overflows before it (certificate " +
           proofs::to_string(status) + ")";
  return "|v| <= " + num(b, "{:.4g}") + ratio;
}

doc::table ranges_table(const json& nom) {
  doc::table t{
      {"representation", "quantity", "min", "max", "format range", "headroom (bits)",
       "certified bound"},
      {},
      "Measured: the smallest and largest value each quantity took in the closed loop. "
      "Certified: the largest |value| the range certificate (Q formats, f32, f64) allows anywhere "
      "in "
      "the scenario's envelope (qmpc certify, which names each argument), and its ratio to the "
      "worst value a sampled run inside the envelope saw (the closed loop here may leave the "
      "envelope); 'none' where the certificate does not reach the quantity. Where the "
      "certificate is refuted or not proven, a bound holds only as long as no value computed "
      "before it overflows."};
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
                        certified_cell(r, q)});
  }
  return t;
}

doc::table sweep_table(const json& sweep) {
  doc::table t{
      {"format", "fraction bits F", "verdict", "closed-loop u divergence (of range)",
       "bits of agreement", "worst du violation (x limit)", "budget hits", "fixed-point events",
       "least headroom (bits)"},
      {},
      fmt::format("Measured: the same scenario in every split of a {}-bit word, with increasing "
                  "fraction bits.",
                  sweep.empty() ? std::string("?") : integer(sweep[0].at("word_bits")))};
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
    const json& rel = e.at("closed_loop_divergence_u").at("relative_to_range");
    if (rel.is_number() && rel.get<double>() <= warn &&
        e.at("fixed_events").get<std::uint64_t>() == 0) {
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

doc::table monte_carlo_table(const json& mc) {
  doc::table t{{"representation", "pass", "warn", "fail",
                "worst du violation p50 / p90 / max (x limit)",
                "u divergence p50 / p90 / max (of range)", "budget-hit rate", "fixed-point events",
                "worst sample"},
               {},
               fmt::format("Measured over {} samples drawn from the envelope (seed {}).",
                           integer(mc.at("samples")), mc.at("seed").dump())};
  const std::uint64_t samples = mc.at("samples").get<std::uint64_t>();
  // "over k of n samples" when some had no number (the data did not fit, or not finite)
  const auto over = [&](const json& spread) {
    const auto k = spread.at("samples").get<std::uint64_t>();
    return k == samples ? std::string() : fmt::format(" (over {} of {} samples)", k, samples);
  };
  for (const json& r : mc.at("summary")) {
    const json& d = r.at("worst_du_violation_fraction");
    const json& v = r.at("closed_loop_divergence_u_relative");
    const json& rate = r.at("budget_hit_rate");
    t.rows.push_back(
        {r.at("scalar").get<std::string>(), integer(r.at("pass")), integer(r.at("warn")),
         integer(r.at("fail")),
         num(d.at("p50")) + " / " + num(d.at("p90")) + " / " + num(d.at("max")) + over(d),
         num(v.at("p50"), "{:.1e}") + " / " + num(v.at("p90"), "{:.1e}") + " / " +
             num(v.at("max"), "{:.1e}") + over(v),
         rate.is_number() ? fmt::format("{:.1f}%", 100 * rate.get<double>()) : "-",
         integer(r.at("fixed_events")),
         r.at("worst_sample").is_null() ? "-" : "#" + integer(r.at("worst_sample"))});
  }
  return t;
}

} // namespace

/// The recommendation's table (qmpc recommend --json): ranked, measured on the target.
doc::table recommendation_table(const json& rec) {
  doc::table t;
  t.header = {"scalar",         "sweeps",      "start",  "move error", "instructions (max)",
              "cycles (model)", "us per step", "period", "code B",     "data B",
              "verdict"};
  for (const json& k : rec.at("candidates")) {
    const bool measured = k.contains("measurement");
    const auto m = [&](const char* key, const char* spec) {
      return measured ? num(k.at(key), spec) : std::string("-");
    };
    t.rows.push_back(
        {k.at("scalar").get<std::string>(), integer(k.at("max_sweeps")),
         k.at("warm_start").get<bool>() ? "warm" : "cold", num(k.at("worst_move_error"), "{:.3g}"),
         measured ? integer(k.at("instructions_max")) : "-", m("modelled_cycles_max", "{:.0f}"),
         m("step_us_modelled", "{:.1f}"),
         measured ? fmt::format("{:.0f}%", 100 * k.at("period_share_modelled").get<double>()) : "-",
         measured ? integer(k.at("measurement").at("footprint").at("code_bytes")) : "-",
         measured ? integer(k.at("measurement").at("footprint").at("data_bytes")) : "-",
         k.at("verdict_in_words").get<std::string>()});
  }
  t.caption = "Move error: the applied move's largest distance from the exact optimum's, as a "
              "fraction of the smallest rate limit, over the closed loop. Instructions are "
              "counted exactly in QEMU; cycles and time are modelled from ARM's instruction "
              "timing tables.";
  return t;
}

// The remedies side by side (qmpc report --remedies): per setting and representation the sweeps
// needed for the accuracy and, at the budget, the errors, the budget hits and the verdict; the
// target's instruction count where it was measured.
doc::table remedies_table(const json& rem) {
  const bool measured = !rem.empty() && !rem.front().at("target_cost").is_null();
  doc::table t;
  t.header = {"setting", "repr.",       "sweeps needed (median)",
              "(worst)", "move error",  "du viol.",
              "u viol.", "budget hits", "verdict"};
  if (measured) {
    t.header.push_back("instructions");
    t.header.push_back("us (model)");
  }
  for (const json& r : rem) {
    const json& need = r.at("sweeps_needed");
    for (const json& c : r.at("representations")) {
      std::vector<std::string> row = {r.at("setting").get<std::string>(),
                                      c.at("scalar").get<std::string>(),
                                      num(need.at("p50"), "{:.0f}"),
                                      num(need.at("max"), "{:.0f}"),
                                      num(c.at("worst_move_error"), "{:.3g}"),
                                      num(c.at("worst_du_violation_fraction"), "{:.3g}"),
                                      num(c.at("worst_u_violation_fraction"), "{:.3g}"),
                                      integer(c.at("budget_hits")) + "/" + integer(c.at("steps")),
                                      c.at("verdict").get<std::string>()};
      if (measured) {
        const json& cost = r.at("target_cost");
        const bool this_one = !cost.is_null() && cost.at("representation") == c.at("scalar");
        row.push_back(this_one ? integer(cost.at("instructions")) +
                                     (cost.at("bits_match") == true ? "" : " (bits differ)")
                               : "-");
        row.push_back(this_one ? num(cost.at("step_us_modelled"), "{:.1f}") : "-");
      }
      t.rows.push_back(std::move(row));
    }
  }
  t.caption = "Sweeps needed: in 50 digits, to bring the applied move within the accuracy; the "
              "median over the constrained steps and the largest (the cap when a step never gets "
              "there). Move error and violations: fractions of the limit, at the budget; move "
              "error within the accuracy on every step is what a remedy must reach within the "
              "budget.";
  if (measured) {
    const json& cost = rem.front().at("target_cost");
    t.caption += " Instructions: the step's exact count on " +
                 cost.at("target").get<std::string>() + " (QEMU) in " +
                 cost.at("representation").get<std::string>() + ", at " +
                 cost.at("case").get<std::string>() +
                 " of each setting's own closed loop; us (model): its cycles as modelled from "
                 "ARM's instruction timing tables, at a clock of " +
                 num(cost.at("clock_mhz"), "{:g}") + " MHz.";
  } else {
    t.caption += " The step's cost on a target: --target (" + target::target_names() +
                 ") adds each setting's exact instruction count and modelled time.";
  }
  return t;
}

doc::document build_document(const json& report) {
  using doc::code;
  using doc::emphasis;
  using doc::link;
  using doc::text;
  doc::document d;
  d.title = "qmpc accuracy report";
  d.paragraph({text(report.at("generator").get<std::string>() + ", report schema " +
                    report.at("schema_version").dump() + ". Each number is "),
               emphasis("measured"),
               text(" (closed-loop simulation, judged in 50 digits against the exact optimum) "
                    "unless marked "),
               emphasis("certified"), text(". Plots: "), link("index.html", "index.html"),
               text("; the tables: "), link("report.md", "report.md"), text("; every number: "),
               link("report.json", "report.json"), text(".")});
  const json& scs = report.at("scenarios");
  std::vector<doc::inline_text> nav;
  for (std::size_t s = 0; s < scs.size(); ++s)
    nav.push_back({link(scenario_title(scs[s]), fmt::format("#scenario-{}", s + 1))});
  d.navigation(std::move(nav));
  for (std::size_t s = 0; s < scs.size(); ++s) {
    const json& sc = scs[s];
    const json& nom = sc.at("nominal");
    d.section(fmt::format("scenario-{}", s + 1));
    d.heading(2, scenario_title(sc));
    const std::string desc = sc.at("description").get<std::string>();
    d.paragraph({text("File "), code(sc.at("file").get<std::string>()),
                 text(" (fingerprint " + sc.at("fingerprint").get<std::string>() + ")" +
                      (desc.empty() ? "." : ": " + desc))});
    if (sc.contains("recommendation")) {
      const json& rec = sc.at("recommendation");
      d.heading(3, fmt::format("Recommendation for {} at {:g} MHz and {:g} Hz (measured on the "
                               "target's instruction set)",
                               rec.at("target").get<std::string>(),
                               rec.at("clock_mhz").get<double>(), rec.at("rate_hz").get<double>()));
      d.paragraph({text(rec.at("summary").get<std::string>())});
      d.add_table(recommendation_table(rec));
      d.note(
          {text(rec.at("compiler").get<std::string>() + "; " + rec.at("qemu").get<std::string>())});
    }
    d.heading(3, "Set-up");
    d.add_table(setup_table(sc));
    d.paragraph({text(reference_sentence(nom))});
    d.heading(3, "Summary");
    d.add_table(summary_table(nom));
    d.note({text(thresholds_sentence(nom))});
    const std::vector<std::string> warnings = warnings_of(sc);
    if (!warnings.empty()) {
      d.heading(3, "Warnings");
      std::vector<doc::inline_text> items;
      for (const auto& w : warnings) items.push_back({text(w)});
      d.bullets(std::move(items));
    }
    d.heading(3, "Closed loop (measured)");
    d.add_plot(trajectory_plot(sc, "y"));
    d.add_plot(trajectory_plot(sc, "u"));
    d.add_plot(trajectory_plot(sc, "du"));
    d.add_plot(divergence_plot(sc));
    d.add_plot(sweeps_plot(sc));
    d.add_plot(kkt_plot(sc));
    d.heading(3, "Ranges");
    d.add_table(ranges_table(nom));
    for (const json& r : nom.at("representations")) {
      const json& c = r.at("certificate");
      if (c.is_null()) continue;
      const proofs::certificate_verdict status = certificate_status(c);
      d.note({text("Range certificate of " + r.at("scalar").get<std::string>() +
                   " over the envelope: " + proofs::to_string(status) +
                   (status == proofs::certificate_verdict::proven
                        ? " overflow-free"
                        : ": " + c.at("first_failure").get<std::string>()) +
                   (status == proofs::certificate_verdict::not_certifiable
                        ? "."
                        : " (qmpc certify writes it with every argument, and --check re-derives "
                          "it)."))});
    }
    const std::string prefix = csv_prefix(s);
    doc::inline_text data = {text("Data: "), link("trajectories", prefix + "-trajectories.csv"),
                             text(", "), link("per-step metrics", prefix + "-steps.csv")};
    if (!sc.at("precision_sweep").empty()) {
      d.heading(3, "Precision sweep (measured)");
      d.add_table(sweep_table(sc.at("precision_sweep")));
      d.paragraph({text(sweep_conclusion(sc.at("precision_sweep"), nom))});
      d.add_plot(precision_plot(sc));
      data.insert(data.end(),
                  {text(", "), link("precision sweep", prefix + "-precision-sweep.csv")});
    }
    if (sc.contains("remedies")) {
      d.heading(3, "Remedies (measured)");
      d.paragraph({text("The seed's settings and each named remedy, the same engine and "
                        "thresholds for every setting (qmpc check --remedies).")});
      d.add_table(remedies_table(sc.at("remedies")));
    }
    if (!sc.at("monte_carlo").is_null()) {
      d.heading(3, "Monte Carlo (measured)");
      d.add_table(monte_carlo_table(sc.at("monte_carlo")));
      d.add_plot(monte_carlo_plot(sc));
      data.insert(data.end(),
                  {text(", "), link("Monte-Carlo samples", prefix + "-monte-carlo.csv")});
    }
    data.insert(data.end(),
                {text("; every number: "), link("report.json", "report.json"), text(".")});
    d.note(std::move(data));
    d.end_section();
  }
  return d;
}

} // namespace qmpc::reports::detail
