// The independent checker: everything re-derived from the file.
#include <qmpc/proofs/certificate.hpp>

#include <map>
#include <sstream>
#include <tuple>

namespace qmpc::proofs {
namespace {

using json = nlohmann::json;

rational rational_of_text(const json& v, const std::string& where) {
  if (!v.is_string()) throw certificate_error(where + ": expected a rational \"p/q\"");
  try {
    return parse_rational(v.get<std::string>());
  } catch (const std::exception& e) {
    throw certificate_error(where + ": " + e.what());
  }
}

std::string show(const rational& x) {
  std::ostringstream s;
  s.precision(10);
  s << to_double(x);
  return s.str();
}

// The rounded datum must be the exact value rounded into the format; the exact values are the
// 50-digit reference's, so a datum may also be the rounding of any value within 2^-100
// (relative) of it.
void expect_rounding(const rmatrix& rounded, const rmatrix& exact, const qformat_exact& f,
                     const std::string& what, std::vector<std::string>& failures) {
  for (int i = 0; i < rounded.rows; ++i)
    for (int j = 0; j < rounded.cols; ++j) {
      const rational& x = exact(i, j);
      const rational tiny = pow2(-100) * (rational(1) + abs_of(x));
      const rational r = rounded(i, j);
      if (f.round(x - tiny) <= r && r <= f.round(x + tiny)) continue;
      failures.push_back("rounded." + what + "(" + std::to_string(i + 1) + ", " +
                         std::to_string(j + 1) + ") = " + show(r) + " is not the exact " + show(x) +
                         " rounded into " + f.name() + " (" + show(f.round(x)) + ")");
      return; // one per matrix is enough to name it
    }
}

void check_data(const step_data& d, std::vector<std::string>& failures) {
  const qformat_exact& f = d.format;
  rmatrix H;
  try {
    H = inverse(d.E);
  } catch (const std::exception&) {
    failures.push_back("exact.E: singular");
    return;
  }
  const rmatrix HMt = multiply(H, transpose(d.M));
  const rmatrix T = multiply(d.M, HMt);
  rmatrix Kx = multiply(H, d.Fx), Kr = multiply(H, d.Fr);
  for (rational& v : Kx.v) v = -v;
  for (rational& v : Kr.v) v = -v;
  rmatrix nd(d.m, 1), inv(d.m, 1);
  for (int i = 0; i < d.m; ++i) {
    nd(i, 0) = -T(i, i);
    inv(i, 0) = rational(1) / T(i, i);
  }
  expect_rounding(d.Cm, d.C, f, "Cm", failures);
  expect_rounding(d.Kx, Kx, f, "Kx", failures);
  expect_rounding(d.Kr, Kr, f, "Kr", failures);
  expect_rounding(d.Mr, d.M, f, "M", failures);
  expect_rounding(d.g0r, d.g0, f, "g0", failures);
  expect_rounding(d.Gur, d.Gu, f, "Gu", failures);
  expect_rounding(d.Gxr, d.Gx, f, "Gx", failures);
  expect_rounding(d.Tdual, T, f, "Tdual", failures);
  expect_rounding(d.neg_diag, nd, f, "neg_diag", failures);
  expect_rounding(d.inv_diag, inv, f, "inv_diag", failures);
  expect_rounding(d.EinvMt, HMt, f, "EinvMt", failures);
}

using bound_key = std::tuple<std::string, int, bool>;

void check_bounds(const json& j, const derivation& r, const qformat_exact& f,
                  std::vector<std::string>& failures) {
  std::map<bound_key, const json*> stated;
  const json& bounds = j.at("bounds");
  if (!bounds.is_array()) throw certificate_error("bounds: expected an array");
  for (const json& b : bounds) {
    if (!b.is_object() || !b.contains("quantity") || !b.contains("index") ||
        !b.contains("every_sweep") || !b.at("quantity").is_string() ||
        !b.at("index").is_number_integer() || !b.at("every_sweep").is_boolean())
      throw certificate_error("bounds: each entry needs quantity, index and every_sweep");
    stated[{b.at("quantity").get<std::string>(), b.at("index").get<int>(),
            b.at("every_sweep").get<bool>()}] = &b;
  }
  for (const quantity_bound& d : r.bounds) {
    const std::string name = d.quantity + "[" + std::to_string(d.index + 1) + "]";
    const auto it = stated.find({d.quantity, d.index, d.every_sweep});
    if (it == stated.end()) {
      failures.push_back("bound " + name + ": missing from the certificate");
      continue;
    }
    const json& b = *it->second;
    stated.erase(it);
    if (!b.contains("min") || !b.contains("max")) {
      failures.push_back("bound " + name + ": no min or max");
      continue;
    }
    const rational lo = rational_of_text(b.at("min"), "bound " + name + ".min");
    const rational hi = rational_of_text(b.at("max"), "bound " + name + ".max");
    if (d.value.lo < lo)
      failures.push_back("bound " + name + ": the stated min " + show(lo) +
                         " is above the re-derived " + show(d.value.lo));
    if (hi < d.value.hi)
      failures.push_back("bound " + name + ": the stated max " + show(hi) +
                         " is below the re-derived " + show(d.value.hi));
    if (d.accumulator) {
      const rational derived = round_up(*d.accumulator, f.accumulator_file_bits());
      if (!b.contains("accumulator_max") ||
          rational_of_text(b.at("accumulator_max"), "bound " + name + ".accumulator_max") < derived)
        failures.push_back("bound " + name +
                           ": the stated accumulator bound is below the re-derived " +
                           show(derived));
    }
  }
  for (const auto& [key, b] : stated)
    failures.push_back("bound " + std::get<0>(key) + "[" + std::to_string(std::get<1>(key) + 1) +
                       "]: stated but not derivable");
}

void check_constants(const json& dual, const dual_constants& c,
                     std::vector<std::string>& failures) {
  const auto upper = [&](const char* key, const rational& derived) {
    if (!dual.contains(key)) return;
    const rational stated = rational_of_text(dual.at(key), std::string("dual.") + key);
    if (stated < derived)
      failures.push_back(std::string("dual.") + key + ": the stated " + show(stated) +
                         " is below the re-derived " + show(derived));
  };
  upper("phi_max", c.phi_max);
  if (c.closes) {
    upper("k_defect", c.k_defect);
    upper("t_defect", c.t_defect);
    upper("descent", c.descent);
    upper("z", c.z);
  }
  const auto rows = [&](const char* key, const std::vector<rational>& derived, bool up) {
    if (!dual.contains(key) || !dual.at(key).is_array() || dual.at(key).size() != derived.size()) {
      failures.push_back(std::string("dual.") + key + ": missing or of another length");
      return;
    }
    for (std::size_t i = 0; i < derived.size(); ++i) {
      const rational s = rational_of_text(dual.at(key)[i], std::string("dual.") + key);
      if (up ? s < derived[i] : derived[i] < s) {
        failures.push_back(std::string("dual.") + key + "[" + std::to_string(i + 1) +
                           "]: the stated " + show(s) + (up ? " is below" : " is above") +
                           " the re-derived " + show(derived[i]));
        return;
      }
    }
  };
  rows("gamma_lo", c.gamma_lo, false);
  rows("gamma_hi", c.gamma_hi, true);
}

std::vector<rational> raw_vector(const json& s, const char* key, const qformat_exact& f,
                                 std::size_t size, const std::string& where) {
  if (!s.contains(key) || !s.at(key).is_array() || s.at(key).size() != size)
    throw certificate_error(where + "." + key + ": expected " + std::to_string(size) +
                            " raw integers");
  std::vector<rational> out;
  for (const json& v : s.at(key)) out.push_back(raw_value(f, v, where + "." + key));
  return out;
}

void check_optimality(const json& opt, const step_data& d, std::vector<std::string>& failures) {
  if (!opt.contains("mu") || !opt.contains("steps") || !opt.at("steps").is_array())
    throw certificate_error("optimality: expected mu and steps");
  const rational mu = rational_of_text(opt.at("mu"), "optimality.mu");
  if (!(mu > 0) || !eigen_lower_bound(d.E, mu)) {
    failures.push_back(
        "optimality.mu: E - mu I is not positive definite, so mu bounds no eigenvalue");
    return;
  }
  const rmatrix H = inverse(d.E);
  const std::size_t nx = static_cast<std::size_t>(d.n + d.q);
  for (const json& s : opt.at("steps")) {
    const std::string where =
        "optimality.steps[k=" + (s.contains("k") ? s.at("k").dump() : "?") + "]";
    step_point pt{raw_vector(s, "x_raw", d.format, nx, where),
                  raw_vector(s, "r_raw", d.format, static_cast<std::size_t>(d.q), where),
                  raw_vector(s, "u_prev_raw", d.format, static_cast<std::size_t>(d.p), where),
                  raw_vector(s, "dU_raw", d.format, static_cast<std::size_t>(d.nu), where),
                  raw_vector(s, "lambda_raw", d.format, static_cast<std::size_t>(d.m), where)};
    const posteriori e = evaluate(d, H, pt);
    if (rational_of_text(s.at("violation"), where + ".violation") != e.violation)
      failures.push_back(where + ".violation: the stated value is not the exact " +
                         show(e.violation));
    if (rational_of_text(s.at("gap"), where + ".gap") != e.gap)
      failures.push_back(where + ".gap: the stated value is not the exact " + show(e.gap));
    if (s.contains("distance_bound") && !s.at("distance_bound").is_null()) {
      const rational b = rational_of_text(s.at("distance_bound"), where + ".distance_bound");
      if (e.violation > 0)
        failures.push_back(where + ".distance_bound: dU is infeasible, so the gap bounds nothing");
      else if (b * b * mu < 2 * e.gap)
        failures.push_back(where + ".distance_bound: " + show(b) + " is below sqrt(2 gap / mu)");
    }
  }
}

} // namespace

check_outcome check(const json& certificate) {
  check_outcome out;
  try {
    const step_data d = step_from_json(certificate);
    check_data(d, out.failures);
    const json& dual = certificate.at("dual");
    if (!dual.is_object() || !dual.contains("s_bar") || !dual.at("s_bar").is_string())
      throw certificate_error("dual.s_bar: expected a rational \"p/q\"");
    dual_choice choice{rational_of_text(dual.at("s_bar"), "dual.s_bar")};
    for (const auto& [key, value] :
         {std::pair{"split", &choice.split}, {"beta", &choice.beta}, {"z_bar", &choice.z_bar}})
      if (dual.contains(key)) *value = rational_of_text(dual.at(key), std::string("dual.") + key);
    const derivation r = derive(d, choice);
    if (!certificate.contains("bounds")) throw certificate_error("bounds: missing");
    check_bounds(certificate, r, d.format, out.failures);
    check_constants(dual, r.dual, out.failures);
    const bool stated_closes = dual.contains("closes") && dual.at("closes") == true;
    if (stated_closes && !r.dual.closes)
      out.failures.push_back("dual.s_bar: the bound does not close at the stated S_bar (" +
                             r.dual.reason + ")");
    if (certificate.contains("optimality"))
      check_optimality(certificate.at("optimality"), d, out.failures);
    out.overflow_free = r.overflow_free;
    const json& verdict = certificate.at("verdict");
    const bool stated_free =
        verdict.contains("overflow_free") && verdict.at("overflow_free") == true;
    if (stated_free && !r.overflow_free)
      out.failures.push_back("verdict: states overflow-free, but the re-derived bounds say: " +
                             r.first_failure);
    if (!stated_free && r.overflow_free)
      out.failures.push_back("verdict: states not proven, but the re-derived bounds prove it");
  } catch (const certificate_error& e) {
    out.failures.push_back(e.what());
  } catch (const std::invalid_argument& e) {
    out.failures.push_back(e.what());
  } catch (const nlohmann::json::exception& e) {
    out.failures.push_back(std::string("malformed: ") + e.what());
  }
  out.pass = out.failures.empty();
  out.summary =
      out.pass ? (out.overflow_free ? "pass: every bound re-derived; overflow-free in the envelope"
                                    : "pass: every bound re-derived; overflow freedom not proven")
               : "fail: " + out.failures.front();
  return out;
}

} // namespace qmpc::proofs
