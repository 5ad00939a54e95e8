// What `qmpc gate` writes: a short table for the terminal, Markdown for a job summary or a
// pull-request comment, JUnit XML (pugixml) for the CI service's test view, and JSON with
// every number.

#include <qmpc/reports/gate.hpp>
#include <qmpc/reports/report.hpp>

#include <fmt/format.h>
#include <pugixml.hpp>

#include <cmath>
#include <map>
#include <sstream>

namespace qmpc::reports::gate {

using json = nlohmann::json;

namespace {

std::string show(const std::optional<double>& v) { return v ? show_value(*v) : "-"; }

json number(const std::optional<double>& v) { return v ? encode_value(*v) : json(nullptr); }

bool is_comparison(const finding& f) {
  return f.what == outcome::unchanged || f.what == outcome::within_tolerance ||
         f.what == outcome::improved || f.what == outcome::regressed;
}

std::string headline(const result& r) {
  std::size_t fails = 0;
  for (const auto& f : r.findings) fails += f.fails ? 1 : 0;
  return fmt::format("{}: {} failing ({} regressed, {} requirements broken, {} missing or new), "
                     "{} improved, {} within tolerance, {} unchanged, {} requirements met",
                     r.passed() ? "PASS" : "FAIL", fails, r.count(outcome::regressed),
                     r.count(outcome::requirement_broken),
                     fails - r.count(outcome::regressed) - r.count(outcome::requirement_broken),
                     r.count(outcome::improved), r.count(outcome::within_tolerance),
                     r.count(outcome::unchanged), r.count(outcome::requirement_met));
}

std::string md(const std::string& s) { return markdown_escape(s); }

} // namespace

std::string to_text(const result& r) {
  std::string out = "qmpc gate: " + headline(r) + "\n";
  for (const auto& w : r.warnings) out += "warning: " + w + "\n";
  for (const auto& c : r.changes) {
    out += "inputs of " + c.scenario + " changed:";
    for (const auto& ch : c.changes)
      out += " " + ch.field + ": " + ch.before + " -> " + ch.after + ";";
    out.back() = '\n';
  }
  const auto section = [&](const char* title, auto keep) {
    std::string lines;
    for (const auto& f : r.findings)
      if (keep(f)) lines += "  " + f.message + "\n";
    if (!lines.empty()) out += std::string(title) + ":\n" + lines;
  };
  section("failing", [](const finding& f) { return f.fails; });
  section("improved", [](const finding& f) { return f.what == outcome::improved; });
  section("within tolerance", [](const finding& f) { return f.what == outcome::within_tolerance; });
  section("allowed", [](const finding& f) {
    return !f.fails && (f.what == outcome::missing || f.what == outcome::added);
  });
  return out;
}

std::string to_markdown(const result& r) {
  std::string out = "## qmpc gate: " + md(headline(r)) + "\n\n";
  for (const auto& w : r.warnings) out += "> **Warning:** " + md(w) + "\n\n";
  if (!r.changes.empty()) {
    out += "### Inputs that changed\n\n| scenario | field | baseline | now |\n|---|---|---|---|\n";
    for (const auto& c : r.changes)
      for (const auto& ch : c.changes)
        out += "| " + md(c.scenario) + " | " + md(ch.field) + " | " + md(ch.before) + " | " +
               md(ch.after) + " |\n";
    out += "\n";
  }
  const auto table = [&](const char* title, auto keep) {
    std::string rows;
    for (const auto& f : r.findings)
      if (keep(f))
        rows += "| " + md(f.scenario) + " | " + md(f.representation) + " | " + md(f.metric) +
                " | " + show(f.baseline) + " | " + show(f.now) + " | " + md(f.rule) + " | " +
                md(std::string(to_string(f.what))) + " |\n";
    if (rows.empty()) return;
    out += std::string("### ") + title +
           "\n\n| scenario | representation | metric | baseline | now | rule | outcome |\n"
           "|---|---|---|---|---|---|---|\n" +
           rows + "\n";
  };
  table("Failures", [](const finding& f) { return f.fails; });
  table("Improvements", [](const finding& f) { return f.what == outcome::improved; });
  table("Within tolerance", [](const finding& f) { return f.what == outcome::within_tolerance; });
  std::size_t held = 0;
  for (const auto& f : r.findings)
    held += !f.fails && (f.what == outcome::unchanged || f.what == outcome::requirement_met ||
                         f.what == outcome::missing || f.what == outcome::added)
                ? 1
                : 0;
  out += fmt::format("{} checks held ({} metrics unchanged, {} requirements met).\n", held,
                     r.count(outcome::unchanged), r.count(outcome::requirement_met));
  return out;
}

std::string to_junit(const result& r) {
  pugi::xml_document doc;
  auto decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node suites = doc.append_child("testsuites");
  suites.append_attribute("name") = "qmpc gate";
  std::map<std::string, std::vector<const finding*>> by_scenario;
  std::vector<std::string> order;
  for (const auto& f : r.findings) {
    if (by_scenario.count(f.scenario) == 0) order.push_back(f.scenario);
    by_scenario[f.scenario].push_back(&f);
  }
  std::size_t tests = 0, failures = 0;
  for (const auto& scenario : order) {
    const auto& list = by_scenario[scenario];
    pugi::xml_node suite = suites.append_child("testsuite");
    suite.append_attribute("name") = scenario.c_str();
    // the environment's and the settings' differences, where a JUnit reader looks
    if (!r.warnings.empty()) {
      pugi::xml_node props = suite.append_child("properties");
      std::string all;
      for (const auto& w : r.warnings) {
        pugi::xml_node p = props.append_child("property");
        p.append_attribute("name") = "warning";
        p.append_attribute("value") = w.c_str();
        all += "warning: " + w + "\n";
      }
      suite.append_child("system-err").append_child(pugi::node_pcdata).set_value(all.c_str());
    }
    std::size_t suite_failures = 0;
    for (const finding* f : list) {
      pugi::xml_node tc = suite.append_child("testcase");
      std::string name = f->representation.empty() ? "(scenario)" : f->representation;
      name += " / " + (f->metric.empty() ? std::string("(present)") : f->metric);
      if (f->what == outcome::requirement_met || f->what == outcome::requirement_broken)
        name += " (requirement)";
      tc.append_attribute("name") = name.c_str();
      tc.append_attribute("classname") = ("qmpc.gate." + scenario).c_str();
      tc.append_attribute("time") = "0";
      if (f->fails) {
        pugi::xml_node failure = tc.append_child("failure");
        failure.append_attribute("message") = f->message.c_str();
        failure.append_attribute("type") = std::string(to_string(f->what)).c_str();
        std::string detail = "baseline: " + show(f->baseline) + "\nnow: " + show(f->now) +
                             "\nrule: " + f->rule + "\n";
        if (is_comparison(*f))
          detail += fmt::format("tolerance: absolute {}, relative {}\n", f->tol.absolute,
                                f->tol.relative);
        failure.append_child(pugi::node_pcdata).set_value(detail.c_str());
        ++suite_failures;
      } else if (f->what != outcome::unchanged && f->what != outcome::requirement_met) {
        tc.append_child("system-out").append_child(pugi::node_pcdata).set_value(f->message.c_str());
      }
    }
    suite.append_attribute("tests") = static_cast<unsigned long long>(list.size());
    suite.append_attribute("failures") = static_cast<unsigned long long>(suite_failures);
    suite.append_attribute("errors") = 0;
    suite.append_attribute("skipped") = 0;
    tests += list.size();
    failures += suite_failures;
  }
  suites.append_attribute("tests") = static_cast<unsigned long long>(tests);
  suites.append_attribute("failures") = static_cast<unsigned long long>(failures);
  std::ostringstream os;
  doc.save(os, "  ", pugi::format_default, pugi::encoding_utf8);
  return os.str();
}

json to_json(const result& r) {
  json findings = json::array();
  for (const auto& f : r.findings) {
    json e = {{"scenario", f.scenario}, {"representation", f.representation},
              {"metric", f.metric},     {"outcome", to_string(f.what)},
              {"fails", f.fails},       {"baseline", number(f.baseline)},
              {"now", number(f.now)},   {"rule", f.rule},
              {"message", f.message}};
    if (is_comparison(f))
      e["tolerance"] = {{"absolute", f.tol.absolute}, {"relative", f.tol.relative}};
    findings.push_back(std::move(e));
  }
  json changes = json::object();
  for (const auto& c : r.changes) {
    json list = json::array();
    for (const auto& ch : c.changes)
      list.push_back({{"field", ch.field}, {"baseline", ch.before}, {"now", ch.after}});
    changes[c.scenario] = list;
  }
  json counts = json::object();
  for (const outcome o :
       {outcome::unchanged, outcome::within_tolerance, outcome::improved, outcome::regressed,
        outcome::requirement_met, outcome::requirement_broken, outcome::missing, outcome::added})
    counts[std::string(to_string(o))] = r.count(o);
  return {{"schema", "qmpc-gate-result"}, {"schema_version", 1},
          {"passed", r.passed()},         {"counts", counts},
          {"warnings", r.warnings},       {"input_changes", changes},
          {"findings", findings}};
}

} // namespace qmpc::reports::gate
