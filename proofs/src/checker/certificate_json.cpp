// The certificate file: every datum exact (rationals as "p/q" strings, rounded data as raw
// integers), every bound as an exact rational with its double for reading.
#include <qmpc/proofs/certificate.hpp>

#include <cstdint>
#include <limits>

namespace qmpc::proofs {

nlohmann::json raw_json(const qformat_exact& f, const rational& x) {
  const integer r = f.raw(x);
  if (r >= 0 && r > integer(std::numeric_limits<std::int64_t>::max()))
    return r.convert_to<std::uint64_t>(); // a bit pattern with the sign bit set
  return r.convert_to<std::int64_t>();
}

rational raw_value(const qformat_exact& f, const nlohmann::json& v, const std::string& where) {
  if (!v.is_number_integer()) throw certificate_error(where + ": expected a raw integer");
  try {
    return f.value(integer(v.dump()));
  } catch (const std::invalid_argument& e) {
    throw certificate_error(where + ": " + e.what());
  }
}

namespace {

using json = nlohmann::json;

json rationals(const rmatrix& a) {
  json rows = json::array();
  for (int i = 0; i < a.rows; ++i) {
    json row = json::array();
    for (int j = 0; j < a.cols; ++j) row.push_back(to_string(a(i, j)));
    rows.push_back(std::move(row));
  }
  return rows;
}

json raws(const rmatrix& a, const qformat_exact& f) {
  json rows = json::array();
  for (int i = 0; i < a.rows; ++i) {
    json row = json::array();
    for (int j = 0; j < a.cols; ++j) row.push_back(raw_json(f, a(i, j)));
    rows.push_back(std::move(row));
  }
  return rows;
}

json box_json(const std::vector<interval>& b, const qformat_exact& f) {
  json lo = json::array(), hi = json::array();
  for (const interval& i : b) {
    lo.push_back(raw_json(f, i.lo));
    hi.push_back(raw_json(f, i.hi));
  }
  return {{"min_raw", lo}, {"max_raw", hi}};
}

json vec_json(const std::vector<rational>& v, bool up) {
  json out = json::array();
  for (const rational& x : v) out.push_back(to_string(up ? round_up(x, 64) : round_down(x, 64)));
  return out;
}

const json& field(const json& j, const std::string& key, const std::string& path) {
  if (!j.is_object() || !j.contains(key))
    throw certificate_error(path + key + ": missing (expected the certificate's " + key + ")");
  return j.at(key);
}

int int_field(const json& j, const std::string& key, const std::string& path) {
  const json& v = field(j, key, path);
  if (!v.is_number_integer()) throw certificate_error(path + key + ": expected an integer");
  constexpr auto lo = std::numeric_limits<int>::min();
  constexpr auto hi = std::numeric_limits<int>::max();
  if (v.is_number_unsigned() ? v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)
                             : (v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi))
    throw certificate_error(path + key + ": expected an integer from " + std::to_string(lo) +
                            " to " + std::to_string(hi) + ", found " + v.dump());
  return v.get<int>();
}

rational rational_of(const json& v, const std::string& where) {
  if (v.is_number_integer()) return rational(integer(v.dump()));
  if (!v.is_string()) throw certificate_error(where + ": expected a rational \"p/q\"");
  try {
    return parse_rational(v.get<std::string>());
  } catch (const std::exception& e) {
    throw certificate_error(where + ": " + e.what());
  }
}

rmatrix matrix_of(const json& j, const std::string& where, bool raw, const qformat_exact& f) {
  if (!j.is_array() || j.empty() || !j.front().is_array())
    throw certificate_error(where + ": expected an array of rows");
  rmatrix a(static_cast<int>(j.size()), static_cast<int>(j.front().size()));
  for (int i = 0; i < a.rows; ++i) {
    const json& row = j[static_cast<std::size_t>(i)];
    if (!row.is_array() || static_cast<int>(row.size()) != a.cols)
      throw certificate_error(where + ": row " + std::to_string(i + 1) + " has another length");
    for (int k = 0; k < a.cols; ++k) {
      const json& v = row[static_cast<std::size_t>(k)];
      const std::string at =
          where + "(" + std::to_string(i + 1) + ", " + std::to_string(k + 1) + ")";
      if (raw) {
        a(i, k) = raw_value(f, v, at);
      } else {
        a(i, k) = rational_of(v, at);
      }
    }
  }
  return a;
}

std::vector<interval> box_of(const json& j, const std::string& where, const qformat_exact& f) {
  const json& lo = field(j, "min_raw", where + ".");
  const json& hi = field(j, "max_raw", where + ".");
  if (!lo.is_array() || !hi.is_array() || lo.size() != hi.size())
    throw certificate_error(where + ": expected min_raw and max_raw of one length");
  std::vector<interval> out;
  for (std::size_t i = 0; i < lo.size(); ++i) {
    out.push_back(
        {raw_value(f, lo[i], where + ".min_raw"), raw_value(f, hi[i], where + ".max_raw")});
  }
  return out;
}

} // namespace

json format_json(const qformat_exact& f) {
  if (f.binary())
    return {{"name", f.name()},
            {"kind", "binary floating point"},
            {"precision", f.precision},
            {"emax", f.emax},
            {"rounding", "nearest even, every operation"},
            {"assumes", "IEEE 754 binary arithmetic: every operation rounded to nearest "
                        "even, gradual underflow (no flush-to-zero, no denormals-are-"
                        "zero), no excess precision (FLT_EVAL_METHOD 0); a fused "
                        "multiply-add rounds once and stays inside the bounds"},
            {"storage_bits", f.storage_bits()},
            {"accumulator_bits", f.accumulator_bits()}};
  return {{"name", f.name()},
          {"integer_bits", f.integer_bits},
          {"fraction_bits", f.fraction_bits},
          {"rounding", to_string(f.rnd)},
          {"overflow", to_string(f.ovf)},
          {"storage_bits", f.storage_bits()},
          {"accumulator_bits", f.accumulator_bits()}};
}

json to_json(const step_data& d, const derivation& r) {
  const qformat_exact& f = d.format;
  json j;
  j["qmpc_certificate"] = 1;
  j["scenario"] = d.scenario;
  j["format"] = format_json(f);
  j["step"] = {{"n", d.n},
               {"q", d.q},
               {"p", d.p},
               {"nu", d.nu},
               {"m", d.m},
               {"max_sweeps", d.max_sweeps},
               {"dual_update", d.incremental ? "incremental" : "full"}};
  j["exact"] = {{"C", rationals(d.C)},   {"E", rationals(d.E)},  {"Fx", rationals(d.Fx)},
                {"Fr", rationals(d.Fr)}, {"M", rationals(d.M)},  {"g0", rationals(d.g0)},
                {"Gu", rationals(d.Gu)}, {"Gx", rationals(d.Gx)}};
  j["rounded"] = {{"Cm", raws(d.Cm, f)},
                  {"Kx", raws(d.Kx, f)},
                  {"Kr", raws(d.Kr, f)},
                  {"M", raws(d.Mr, f)},
                  {"g0", raws(d.g0r, f)},
                  {"Gu", raws(d.Gur, f)},
                  {"Gx", raws(d.Gxr, f)},
                  {"Tdual", raws(d.Tdual, f)},
                  {"neg_diag", raws(d.neg_diag, f)},
                  {"inv_diag", raws(d.inv_diag, f)},
                  {"EinvMt", raws(d.EinvMt, f)}};
  j["envelope"] = {{"xm", box_json(d.xm, f)},
                   {"dx", box_json(d.dx, f)},
                   {"r", box_json(d.r, f)},
                   {"u_prev", box_json(d.u_prev, f)}};
  const dual_constants& c = r.dual;
  json dual = {{"s_bar", to_string(c.s_bar)},
               {"s_bar_value", to_double(c.s_bar)},
               {"argument", c.split == 0 ? "entrywise" : "semidefinite"},
               {"split", to_string(c.split)},
               {"beta", to_string(c.beta)},
               {"z_bar", to_string(c.z_bar)},
               {"closes", c.closes},
               {"reason", c.reason},
               {"phi_max", to_string(round_up(c.phi_max, 64))},
               {"gamma_lo", vec_json(c.gamma_lo, false)},
               {"gamma_hi", vec_json(c.gamma_hi, true)}};
  if (c.closes || !c.gamma_lo.empty()) {
    dual["k_defect"] = to_string(round_up(c.k_defect, 64));
    dual["t_defect"] = to_string(round_up(c.t_defect, 64));
    dual["descent"] = to_string(round_up(c.descent, 64));
    dual["z"] = to_string(round_up(c.z, 64));
  }
  j["dual"] = dual;
  json bounds = json::array();
  for (const quantity_bound& b : r.bounds) {
    json e = {{"quantity", b.quantity},
              {"index", b.index},
              {"every_sweep", b.every_sweep},
              {"min", to_string(b.value.lo)},
              {"max", to_string(b.value.hi)},
              {"min_value", to_double(b.value.lo)},
              {"max_value", to_double(b.value.hi)},
              {"integer_bits_needed",
               f.binary() ? json() : json(f.integer_bits_needed(b.value.lo, b.value.hi))},
              {"argument", b.argument}};
    if (b.accumulator) {
      const rational acc = round_up(*b.accumulator, f.accumulator_file_bits());
      e["accumulator_max"] = to_string(acc);
      e["accumulator_max_value"] = to_double(acc);
    }
    bounds.push_back(std::move(e));
  }
  j["bounds"] = std::move(bounds);
  j["verdict"] = {{"overflow_free", r.overflow_free}, {"first_failure", r.first_failure}};
  return j;
}

step_data step_from_json(const json& j) {
  if (!j.is_object() || !j.contains("qmpc_certificate") || j.at("qmpc_certificate") != 1)
    throw certificate_error("qmpc_certificate: expected 1 (a qmpc certificate file)");
  step_data d;
  if (j.contains("scenario") && j.at("scenario").is_string())
    d.scenario = j.at("scenario").get<std::string>();
  const json& fj = field(j, "format", "");
  qformat_exact& f = d.format;
  if (fj.is_object() && fj.contains("kind") && fj.at("kind") == "binary floating point") {
    const int p = int_field(fj, "precision", "format.");
    const int emax = int_field(fj, "emax", "format.");
    bool ieee = false; // emax = 2^(k - 1) - 1, at most 64 bits in all
    for (int k = 2; k <= 15; ++k) ieee = ieee || emax == (1 << (k - 1)) - 1;
    if (p < 2 || p > 62 || !ieee)
      throw certificate_error("format: expected a binary floating-point format's precision (2 to "
                              "62 bits) and emax = 2^(k - 1) - 1");
    f = qformat_exact::binary_format(p, emax);
    if (f.total_bits() > 64)
      throw certificate_error("format: expected a binary floating-point format of at most 64 bits");
  } else {
    f.integer_bits = int_field(fj, "integer_bits", "format.");
    f.fraction_bits = int_field(fj, "fraction_bits", "format.");
    if (f.integer_bits < 0 || f.fraction_bits < 0 || f.total_bits() > 64)
      throw certificate_error(
          "format: expected integer and fraction bits of a Q format of at most 64 bits");
    const json& rj = field(fj, "rounding", "format.");
    const std::string rs = rj.is_string() ? rj.get<std::string>() : "";
    if (rs == "floor")
      f.rnd = rounding::floor;
    else if (rs == "nearest")
      f.rnd = rounding::nearest;
    else if (rs == "even")
      f.rnd = rounding::even;
    else
      throw certificate_error("format.rounding: expected floor, nearest or even");
    const json& oj = field(fj, "overflow", "format.");
    const std::string os = oj.is_string() ? oj.get<std::string>() : "";
    if (os == "saturate")
      f.ovf = overflow::saturate;
    else if (os == "wrap")
      f.ovf = overflow::wrap;
    else if (os == "checked")
      f.ovf = overflow::checked;
    else
      throw certificate_error("format.overflow: expected saturate, wrap or checked");
  }
  const json& sj = field(j, "step", "");
  d.n = int_field(sj, "n", "step.");
  d.q = int_field(sj, "q", "step.");
  d.p = int_field(sj, "p", "step.");
  d.nu = int_field(sj, "nu", "step.");
  d.m = int_field(sj, "m", "step.");
  d.max_sweeps = int_field(sj, "max_sweeps", "step.");
  if (sj.contains("dual_update")) {
    const json& u = sj.at("dual_update");
    if (u != "incremental" && u != "full")
      throw certificate_error("step.dual_update: expected incremental or full");
    d.incremental = u == "incremental";
  } else if (f.binary()) {
    throw certificate_error("step.dual_update: missing (expected incremental or full: it "
                            "decides the floating-point step's rounding)");
  }
  const json& ej = field(j, "exact", "");
  const auto exact = [&](const char* k) {
    return matrix_of(field(ej, k, "exact."), std::string("exact.") + k, false, f);
  };
  d.C = exact("C");
  d.E = exact("E");
  d.Fx = exact("Fx");
  d.Fr = exact("Fr");
  d.M = exact("M");
  d.g0 = exact("g0");
  d.Gu = exact("Gu");
  d.Gx = exact("Gx");
  const json& rdj = field(j, "rounded", "");
  const auto rounded = [&](const char* k) {
    return matrix_of(field(rdj, k, "rounded."), std::string("rounded.") + k, true, f);
  };
  d.Cm = rounded("Cm");
  d.Kx = rounded("Kx");
  d.Kr = rounded("Kr");
  d.Mr = rounded("M");
  d.g0r = rounded("g0");
  d.Gur = rounded("Gu");
  d.Gxr = rounded("Gx");
  d.Tdual = rounded("Tdual");
  d.neg_diag = rounded("neg_diag");
  d.inv_diag = rounded("inv_diag");
  d.EinvMt = rounded("EinvMt");
  const json& env = field(j, "envelope", "");
  d.xm = box_of(field(env, "xm", "envelope."), "envelope.xm", f);
  d.dx = box_of(field(env, "dx", "envelope."), "envelope.dx", f);
  d.r = box_of(field(env, "r", "envelope."), "envelope.r", f);
  d.u_prev = box_of(field(env, "u_prev", "envelope."), "envelope.u_prev", f);
  return d;
}

} // namespace qmpc::proofs
