// qmpc recommend (recommend.hpp): screen, judge, measure, rank, say why.

#include <qmpc/proofs/certify.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/recommend.hpp>
#include <qmpc/verify/cancel.hpp>
#include <qmpc/verify/check.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace qmpc::target {
namespace {

/// Every split of a word: q(w-1).0 ... q0.(w-1).
std::vector<std::string> splits(int word) {
  std::vector<std::string> out;
  for (int i = word - 1; i >= 0; --i) out.push_back(fmt::format("q{}.{}", i, word - 1 - i));
  return out;
}

bool fails_outright(const verify::representation_check& c) {
  return c.unfit.has_value() || c.non_finite || c.events.wraps > 0;
}

/// Formats of each word the shortlist keeps.
constexpr std::size_t shortlisted_per_word = 2;
constexpr std::array<int, 2> word_lengths = {16, 32};
/// The budgets tried, as multiples of the one exact arithmetic needs, while no candidate is
/// accurate.
constexpr std::array<int, 2> larger_budgets = {2, 4};

/// The screen: f64, f32 and every split of each word, at the scenario's budget.
verify::check_settings screen_settings_of(const recommend_settings& st) {
  verify::check_settings s;
  s.accuracy = st.accuracy;
  s.scalars = {"f64", "f32"};
  for (const int word : word_lengths)
    for (const std::string& q : splits(word)) s.scalars.push_back(q);
  return s;
}

/// The shortlist's check: the sweeps exact arithmetic needs came from the screen, not again.
verify::check_settings candidate_settings(const verify::check_settings& screen,
                                          std::vector<std::string> names) {
  verify::check_settings cs = screen;
  cs.scalars = std::move(names);
  cs.sweep_cap = 1;
  return cs;
}

scenario at_budget(const scenario& sc, int budget, bool warm) {
  scenario v = sc;
  v.problem.solver.max_sweeps = budget;
  v.problem.options.warm_start = warm;
  return v;
}

/// The two most accurate formats of each word at the scenario's budget (among those that hold
/// the data and neither wrap nor go non-finite), after f64 and f32.
std::vector<std::string> shortlist(const verify::check_report& screen) {
  std::vector<std::string> out = {"f64", "f32"};
  for (const int bits : word_lengths) {
    std::vector<const verify::representation_check*> word;
    for (const auto& c : screen.representations) {
      if (c.scalar.front() != 'q' || fails_outright(c)) continue;
      if (parse_scalar_name(c.scalar).format.total_bits() == bits) word.push_back(&c);
    }
    std::stable_sort(word.begin(), word.end(), [](const auto* a, const auto* b) {
      return a->worst_move_error < b->worst_move_error;
    });
    for (std::size_t i = 0; i < word.size() && i < shortlisted_per_word; ++i)
      out.push_back(word[i]->scalar);
  }
  return out;
}

candidate judged(const verify::representation_check& c, int budget, bool warm, bool scenario_budget,
                 double accuracy) {
  candidate k;
  k.scalar = c.scalar;
  k.max_sweeps = budget;
  k.warm_start = warm;
  k.scenario_budget = scenario_budget;
  k.result = c.result;
  k.worst_move_error = c.worst_move_error;
  k.budget_hits = c.budget_hits;
  k.steps = c.steps;
  k.worst_du_violation = c.worst_du.fraction;
  k.worst_u_violation = c.worst_u.fraction;
  k.fixed_events = c.events.total();
  if (c.unfit) k.unfit = c.unfit->message;
  k.accurate =
      !fails_outright(c) && c.result != verify::verdict::fail && c.worst_move_error <= accuracy;
  return k;
}

std::string settings_in_words(const candidate& k) {
  return fmt::format("{}, {} sweeps{}, {}", k.scalar, k.max_sweeps,
                     k.scenario_budget ? " (the scenario's)" : "",
                     k.warm_start ? "warm start" : "cold start");
}

std::string why_not(const candidate& k, double accuracy) {
  if (!k.unfit.empty()) return k.unfit;
  if (!k.accurate)
    return fmt::format(
        "the applied move departs from the exact optimum by {:.3g} of the smallest "
        "rate limit{} (required: {:.3g}){}",
        k.worst_move_error,
        k.mc_worst_move_error >= 0
            ? fmt::format(", {:.3g} over the Monte-Carlo samples", k.mc_worst_move_error)
            : "",
        accuracy,
        k.budget_hits > 0
            ? fmt::format("; the budget runs out on {} of {} steps", k.budget_hits, k.steps)
            : "");
  if (k.cost && !k.cost->bits_match) {
    for (const case_cost& c : k.cost->cases)
      if (!c.bits_match) return "the target's answer differs from the host's: " + c.mismatch;
  }
  if (!k.certificate.empty() &&
      k.certificate != proofs::to_string(proofs::certificate_verdict::proven))
    return "overflow freedom required: " + k.certificate;
  if (!k.fits) return fmt::format("{:.0f}% of the sample period", 100 * k.period_share);
  return {};
}

// With require_proven a candidate in a Q format, f32 or f64 fits only when its certificate says
// proven.
void certify_candidate(candidate& k, const scenario& v) {
  k.certificate = overflow_certificate(v, k.scalar, k.warm_start);
  if (!k.certificate.empty() &&
      k.certificate != proofs::to_string(proofs::certificate_verdict::proven))
    k.fits = false;
}

void rank(std::vector<candidate>& all) {
  const auto tier = [](const candidate& k) { return k.fits ? 0 : (k.accurate ? 1 : 2); };
  std::stable_sort(all.begin(), all.end(), [&](const candidate& a, const candidate& b) {
    if (tier(a) != tier(b)) return tier(a) < tier(b);
    if (tier(a) < 2) return a.modelled_cycles < b.modelled_cycles;
    return a.worst_move_error < b.worst_move_error;
  });
}

std::string summary(const recommendation& r) {
  const auto period_us = 1e6 / r.rate_hz;
  std::string s;
  const candidate* best = nullptr;
  for (const candidate& k : r.candidates)
    if (k.fits) {
      best = &k;
      break;
    }
  if (r.require_proven)
    s = "Required: a step proven overflow-free over the envelope (qmpc certify). ";
  if (best == nullptr) {
    s += fmt::format("Nothing meets the requirement on {} at {:g} MHz and {:g} Hz.", r.target,
                     r.clock_mhz, r.rate_hz);
    const candidate* cheapest_accurate = nullptr;
    for (const candidate& k : r.candidates)
      if (k.accurate && k.cost && k.cost->bits_match &&
          (cheapest_accurate == nullptr || k.modelled_cycles < cheapest_accurate->modelled_cycles))
        cheapest_accurate = &k;
    if (cheapest_accurate != nullptr) {
      const double needed_mhz = cheapest_accurate->modelled_cycles * r.rate_hz / 1e6;
      s += fmt::format(" The cheapest accurate one, {}, takes {:.0f} us of the {:.0f} us period: "
                       "it needs a part of at least {:.0f} MHz, or a rate of at most {:.0f} Hz.",
                       settings_in_words(*cheapest_accurate), cheapest_accurate->step_us, period_us,
                       std::ceil(needed_mhz), 1e6 / cheapest_accurate->step_us);
    } else {
      const candidate* closest = nullptr;
      int largest = r.scenario_budget;
      for (const candidate& k : r.candidates) {
        largest = std::max(largest, k.max_sweeps);
        if (closest == nullptr || k.worst_move_error < closest->worst_move_error ||
            (k.worst_move_error == closest->worst_move_error &&
             k.modelled_cycles < closest->modelled_cycles))
          closest = &k;
      }
      s += fmt::format(" No candidate brings the applied move within {:g} of the smallest rate "
                       "limit of the exact optimum at any budget tried (up to {} sweeps; exact "
                       "arithmetic needs {} on the reference loop's steps).",
                       r.accuracy, largest, r.needed_budget);
      if (closest != nullptr)
        s += fmt::format(" The closest is {}: {:.3g} of the limit{}.", settings_in_words(*closest),
                         closest->worst_move_error,
                         closest->cost
                             ? fmt::format(", {:.3g} M instructions, {:.0f}% of the "
                                           "period",
                                           static_cast<double>(closest->instructions) / 1e6,
                                           100 * closest->period_share)
                             : "");
      if (closest != nullptr && closest->budget_hits == 0)
        s += " Its sweeps end at the stop test (||dlambda||^2 < tolerance) on every step, not at "
             "the budget: the test stops them short of the optimum.";
      s += " Within the budgets tried, more sweeps did not close the gap: what would is a solver "
           "that converges (a remedy beyond the seed) or a looser --accuracy.";
    }
    return s;
  }
  s += fmt::format("Recommended: {}: {:.3g} M instructions, {:.0f} us of the {:.0f} us period at "
                   "{:g} MHz ({:.0f}%, modelled cycles), applied moves within {:.2g} of the "
                   "smallest rate limit of the exact optimum.",
                   settings_in_words(*best), static_cast<double>(best->instructions) / 1e6,
                   best->step_us, period_us, r.clock_mhz, 100 * best->period_share,
                   best->worst_move_error);
  for (const candidate& k : r.candidates) {
    if (&k == best || (k.scalar == best->scalar && k.fits)) continue;
    if (k.fits) {
      s += fmt::format(" {}: {:.2g}x the cycles.", settings_in_words(k),
                       k.modelled_cycles / best->modelled_cycles);
      continue;
    }
    if (k.cost && k.modelled_cycles > 0 && k.accurate)
      s += fmt::format(" {}: rejected, {} ({:.2g}x the cycles).", settings_in_words(k),
                       why_not(k, r.accuracy), k.modelled_cycles / best->modelled_cycles);
  }
  return s;
}

} // namespace

std::string overflow_certificate(const scenario& sc, const std::string& scalar, bool warm_start) {
  const scalar_spec spec = parse_scalar_name(scalar);
  if (!proofs::exact_format(spec)) return {};
  if (!sc.envelope) return "no envelope to certify over";
  if (warm_start) return "not certified: the certificate covers the cold-started step";
  try {
    const proofs::range_summary c = proofs::certified_ranges(sc, spec);
    const std::string verdict = proofs::to_string(c.verdict);
    return c.verdict == proofs::certificate_verdict::proven ? verdict
                                                            : verdict + ": " + c.first_failure;
  } catch (const std::exception& e) {
    return std::string(proofs::to_string(proofs::certificate_verdict::not_certifiable)) + ": " +
           e.what();
  }
}

recommendation recommend(const scenario& sc, const recommend_settings& st) {
  const auto start = std::chrono::steady_clock::now();
  const target_spec& t = find_target(st.target);
  const toolchain tools = find_toolchain();
  recommendation r;
  r.scenario = sc.file;
  r.target = t.name;
  r.clock_mhz = clock_mhz_of(t, st.clock_mhz);
  r.rate_hz = st.rate_hz;
  r.accuracy = st.accuracy;
  r.require_proven = st.require_proven;
  r.scenario_budget = sc.problem.solver.max_sweeps;
  r.monte_carlo = sc.envelope ? std::max(0, st.monte_carlo) : 0;
  r.seed = st.seed;
  r.compiler = tools.cxx_version;
  r.qemu = tools.qemu_version;

  const verify::check_settings screen_settings = screen_settings_of(st);
  const verify::check_report screen = verify::run_check(sc, screen_settings, st.threads);
  r.needed_budget = std::max(r.scenario_budget, static_cast<int>(screen.sweeps_needed.max));
  const std::vector<std::string> names = shortlist(screen);

  // the scenario's budget, the one exact arithmetic needs, and, while no candidate is accurate,
  // twice and four times that
  const auto judge_at = [&](int budget) {
    for (const bool warm : {false, true}) {
      const scenario v = at_budget(sc, budget, warm);
      const verify::check_settings cs = candidate_settings(screen_settings, names);
      // the scenario's own check and, with the same candidates, one per envelope sample (a
      // candidate is accurate only when accurate in all): independent checks, one a thread (a
      // check's reference loop runs before its representations, which threads inside one
      // check would wait for), the threads left over inside each; of a sample's check only
      // what the candidates are judged by is kept (per representation the worst move error and
      // whether it failed), in order whatever the thread count
      const std::size_t jobs = 1 + static_cast<std::size_t>(r.monte_carlo);
      const int threads = std::max(1, st.threads);
      const int outer =
          static_cast<int>(std::min<std::size_t>(jobs, static_cast<std::size_t>(threads)));
      const int inner = std::max(1, threads / outer); // the rest, inside each check
      verify::check_report rep;
      std::vector<std::vector<std::pair<double, bool>>> sample(jobs - 1);
      verify::parallel_for(jobs, threads, [&](std::size_t i) {
        if (i == 0) {
          rep = verify::run_check(v, cs, inner);
          return;
        }
        const verify::check_report s =
            verify::run_check(draw_from_envelope(v, st.seed, i - 1), cs, inner);
        for (const verify::representation_check& c : s.representations)
          sample[i - 1].emplace_back(c.worst_move_error,
                                     fails_outright(c) || c.result == verify::verdict::fail);
      });
      verify::throw_if_cancelled();
      std::vector<double> mc_worst(rep.representations.size(), r.monte_carlo > 0 ? 0.0 : -1.0);
      std::vector<bool> mc_bad(rep.representations.size(), false);
      for (const auto& s : sample)
        for (std::size_t j = 0; j < s.size(); ++j) {
          mc_worst[j] = std::max(mc_worst[j], s[j].first);
          if (s[j].second) mc_bad[j] = true;
        }
      std::vector<candidate> judged_here;
      std::vector<std::size_t> runs; // every candidate that runs is measured, accurate or not
      for (std::size_t j = 0; j < rep.representations.size(); ++j) {
        const verify::representation_check& c = rep.representations[j];
        candidate k = judged(c, budget, warm, budget == r.scenario_budget, st.accuracy);
        k.mc_worst_move_error = mc_worst[j];
        if (r.monte_carlo > 0 && (mc_bad[j] || mc_worst[j] > st.accuracy)) k.accurate = false;
        if (!fails_outright(c)) runs.push_back(judged_here.size());
        judged_here.push_back(std::move(k));
      }
      // each measurement is a compile and a QEMU run of its own (its own scratch directory):
      // on the same threads, the results in the candidates' order
      verify::parallel_for(runs.size(), threads, [&](std::size_t i) {
        candidate& k = judged_here[runs[i]];
        k.cost = measure_step(v, parse_scalar_name(k.scalar), t, tools);
      });
      verify::throw_if_cancelled();
      for (candidate& k : judged_here) {
        if (k.cost) {
          for (const case_cost& cc : k.cost->cases) {
            k.instructions = std::max(k.instructions, cc.instructions);
            k.modelled_cycles = std::max(k.modelled_cycles, cc.modelled_cycles);
          }
          k.step_us = modelled_us(k.modelled_cycles, r.clock_mhz);
          k.period_share = k.step_us * r.rate_hz / 1e6;
          k.fits = k.accurate && k.cost->bits_match && k.period_share <= 1;
        }
        if (st.require_proven) certify_candidate(k, v);
        k.verdict_in_words = k.fits ? "fits" : why_not(k, st.accuracy);
        r.candidates.push_back(std::move(k));
      }
    }
  };
  judge_at(r.scenario_budget);
  const auto any_accurate = [&] {
    return std::any_of(r.candidates.begin(), r.candidates.end(),
                       [](const candidate& k) { return k.accurate; });
  };
  if (r.needed_budget > r.scenario_budget) judge_at(r.needed_budget);
  for (const int factor : larger_budgets)
    if (!any_accurate()) judge_at(factor * r.needed_budget);
  rank(r.candidates);
  r.summary = summary(r);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

verify::work_estimate estimate_recommend(const scenario& sc, const recommend_settings& st) {
  const verify::check_settings screen = screen_settings_of(st);
  verify::work_estimate w = verify::estimate_check(sc, screen, screen.scalars.size());
  // the sweeps exact arithmetic needs are counted up to the screen's cap
  const int budget = sc.problem.solver.max_sweeps;
  const int needed = std::max(budget, screen.sweep_cap);
  std::vector<int> budgets = {budget};
  if (needed > budget) budgets.push_back(needed);
  for (const int factor : larger_budgets) budgets.push_back(factor * needed);
  const std::size_t candidates = 2 + shortlisted_per_word * word_lengths.size();
  const verify::check_settings cs =
      candidate_settings(screen, std::vector<std::string>(candidates, "f64"));
  const int samples = sc.envelope ? st.monte_carlo : 0;
  for (const int b : budgets)
    for (const bool warm : {false, true}) {
      const scenario v = at_budget(sc, b, warm);
      const verify::work_estimate one = verify::estimate_check(v, cs, candidates);
      for (int i = 0; i <= samples; ++i) w += one;
      // each candidate's closed loop recorded on the host for its target cases (measure_step)
      for (std::size_t k = 0; k < candidates; ++k) w += verify::estimate_loop(v);
      if (st.require_proven && !warm && sc.envelope) // (the certificate is for a cold start)
        for (std::size_t k = 0; k < candidates; ++k)
          w += verify::estimate_certify(
              v, proofs::sampled_inputs(v, proofs::range_summary_options()), false);
    }
  w.lowered_by =
      fmt::format("--monte-carlo or the scenario's simulation.steps (its "
                  "solver.max_sweeps counts only above the sweep cap, {}){}",
                  screen.sweep_cap, st.require_proven ? ", or leave out --require-proven" : "");
  return w;
}

std::string to_text(const recommendation& r) {
  std::string s = fmt::format(
      "{} on {} at {:g} MHz, {:g} Hz ({:.0f} us period); accuracy: applied move within {:g} of "
      "the smallest rate limit of the exact optimum, every step of the closed loop{}\n"
      "the scenario's budget: {} sweeps; exact arithmetic needs {} to meet the accuracy on every "
      "step\n{}; {}\n\n",
      r.scenario, r.target, r.clock_mhz, r.rate_hz, 1e6 / r.rate_hz, r.accuracy,
      r.monte_carlo > 0 ? fmt::format(" and of {} Monte-Carlo samples from the envelope (seed {})",
                                      r.monte_carlo, r.seed)
                        : "",
      r.scenario_budget, r.needed_budget, r.compiler, r.qemu);
  s += fmt::format("{:<10} {:>7} {:<5} {:>9} {:>11} {:>13} {:>9} {:>7} {:>8} {:>8}  {}\n", "scalar",
                   "sweeps", "start", "move err", "instr (max)", "cycles model", "us/step",
                   "period", "code B", "data B", "verdict");
  for (const candidate& k : r.candidates) {
    const bool measured = k.cost.has_value();
    s += fmt::format("{:<10} {:>7} {:<5} {:>9.3g} {:>11} {:>13} {:>9} {:>7} {:>8} {:>8}  {}\n",
                     k.scalar, k.max_sweeps, k.warm_start ? "warm" : "cold", k.worst_move_error,
                     measured ? fmt::format("{}", k.instructions) : "-",
                     measured ? fmt::format("{:.0f}", k.modelled_cycles) : "-",
                     measured ? fmt::format("{:.1f}", k.step_us) : "-",
                     measured ? fmt::format("{:.0f}%", 100 * k.period_share) : "-",
                     measured ? fmt::format("{}", k.cost->size.code_bytes) : "-",
                     measured ? fmt::format("{}", k.cost->size.data_bytes) : "-",
                     k.verdict_in_words);
  }
  s += "\n" + r.summary +
       "\n(cycles and time are modelled from ARM's instruction timing tables; "
       "instruction counts are measured exactly)\n";
  return s;
}

nlohmann::json to_json(const measurement& m) {
  nlohmann::json cases = nlohmann::json::array();
  for (const case_cost& c : m.cases)
    cases.push_back({{"case", c.host.name},
                     {"step", c.host.step},
                     {"host_status", c.host.status},
                     {"host_sweeps", c.host.sweeps},
                     {"computed_sweeps", c.host.computed_sweeps},
                     {"instructions", c.instructions},
                     {"modelled_cycles", c.modelled_cycles},
                     {"by_class", c.classes},
                     {"by_function", c.functions},
                     {"by_mnemonic", c.mnemonics},
                     {"bits_match", c.bits_match},
                     {"mismatch", c.mismatch}});
  return {{"target", m.target},
          {"scalar", m.representation},
          {"cases", cases},
          {"bits_match", m.bits_match},
          {"footprint",
           {{"code_bytes", m.size.code_bytes},
            {"data_bytes", m.size.data_bytes},
            {"workspace_bytes", m.size.workspace_bytes},
            {"code_by_function", m.size.code_by_function},
            {"heap_symbols", m.size.heap_symbols}}},
          {"compiler", m.compiler},
          {"qemu", m.qemu},
          {"seconds", m.seconds}};
}

nlohmann::json to_json(const recommendation& r) {
  nlohmann::json cands = nlohmann::json::array();
  for (const candidate& k : r.candidates) {
    nlohmann::json j = {{"scalar", k.scalar},
                        {"max_sweeps", k.max_sweeps},
                        {"warm_start", k.warm_start},
                        {"scenario_budget", k.scenario_budget},
                        {"verdict", verify::to_string(k.result)},
                        {"worst_move_error", k.worst_move_error},
                        {"mc_worst_move_error", k.mc_worst_move_error},
                        {"budget_hits", k.budget_hits},
                        {"steps", k.steps},
                        {"worst_du_violation_fraction", k.worst_du_violation},
                        {"worst_u_violation_fraction", k.worst_u_violation},
                        {"fixed_events", k.fixed_events},
                        {"unfit", k.unfit},
                        {"accurate", k.accurate},
                        {"fits", k.fits},
                        {"certificate", k.certificate.empty() ? nlohmann::json(nullptr)
                                                              : nlohmann::json(k.certificate)},
                        {"verdict_in_words", k.verdict_in_words}};
    if (k.cost) {
      j["instructions_max"] = k.instructions;
      j["modelled_cycles_max"] = k.modelled_cycles;
      j["step_us_modelled"] = k.step_us;
      j["period_share_modelled"] = k.period_share;
      j["measurement"] = to_json(*k.cost);
    }
    cands.push_back(std::move(j));
  }
  return {{"scenario", r.scenario},
          {"target", r.target},
          {"clock_mhz", r.clock_mhz},
          {"rate_hz", r.rate_hz},
          {"accuracy", r.accuracy},
          {"require_proven", r.require_proven},
          {"monte_carlo_samples", r.monte_carlo},
          {"seed", r.seed},
          {"scenario_budget", r.scenario_budget},
          {"needed_budget", r.needed_budget},
          {"candidates", cands},
          {"summary", r.summary},
          {"compiler", r.compiler},
          {"qemu", r.qemu},
          {"seconds", r.seconds}};
}

} // namespace qmpc::target
