#include "certify_cmd.hpp"

#include "output.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/proofs/certificate.hpp>
#include <qmpc/proofs/certify.hpp>
#include <qmpc/verify/work.hpp>

namespace qmpc::cli {
namespace {

int check_file(const std::string& path, std::ostream& out) {
  std::string text;
  try {
    text = read_input_file(path);
  } catch (const input_refusal& r) {
    throw certify_input_error(path + ": (certificate): expected " + r.what());
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw certify_input_error(path + ": (certificate): expected JSON, " + e.what());
  }
  if (const auto repeated = repeated_json_key(text))
    throw certify_input_error(path + ": " + *repeated + ": expected " + repeated_key_expected);
  if (!j.is_object() || !j.contains("qmpc_certificate"))
    throw certify_input_error(path + ": qmpc_certificate: expected a qmpc certificate file");
  const proofs::check_outcome c = proofs::check(j);
  out << path << ": " << c.summary << '\n';
  for (std::size_t i = 1; i < c.failures.size(); ++i) out << "  also: " << c.failures[i] << '\n';
  return c.pass ? 0 : 1;
}

} // namespace

int run_certify(const certify_request& r, std::ostream& out) {
  if (!r.check.empty()) return check_file(r.check, out);
  if (r.scenario.empty())
    throw certify_input_error("scenario: expected a scenario file (or --check FILE)");
  const scalar_spec spec = parse_scalar_name(r.scalar);
  const bool fixed = spec.kind == scalar_spec::family::fixed;
  if (!proofs::exact_format(spec))
    throw certify_input_error(std::string("--scalar: expected ") + proofs::certifiable_scalars +
                              ", found '" + r.scalar + "'");
  if (!fixed && r.word > 0)
    throw certify_input_error("--word: the splits of a word are Q formats; expected no --word "
                              "with '" +
                              r.scalar + "'");
  const scenario sc = load_scenario(r.scenario);
  proofs::certify_options o;
  o.samples = r.samples;
  o.corners = !r.no_corners;
  o.seed = r.seed;
  if (fixed && !r.no_word) o.word = r.word > 0 ? r.word : spec.format.storage_bits();
  proofs::require_certifiable(sc, *proofs::exact_format(spec)); // bad input before the cap
  // (the certificate is checked before it is written)
  verify::require_within(verify::estimate_certify(sc, proofs::sampled_inputs(sc, o), true),
                         r.max_work, "--max-work");
  const proofs::certify_result res = proofs::certify(sc, spec, o);
  if (res.unfit) { // no step to certify: a finding (exit 1), and no certificate to write
    if (r.json) {
      write_output("-", proofs::certify_json(res).dump(1) + "\n", out);
    } else {
      write_output("-",
                   proofs::certify_text(res) +
                       (r.out.empty() || r.out == "-"
                            ? ""
                            : "certificate: none, nothing written to " + r.out + "\n"),
                   out);
    }
    return 1;
  }
  const nlohmann::json cert = proofs::certificate_json(res);
  const std::string file = cert.dump(1) + "\n";
  // the certificate is checked before anything is written
  const proofs::check_outcome c = proofs::check(cert);
  if (!c.pass) throw std::logic_error("the certificate failed its own check: " + c.summary);
  if (!r.out.empty()) write_output(r.out, file, out);
  if (r.json) {
    if (r.out != "-") write_output("-", file, out);
  } else {
    write_output("-",
                 proofs::certify_text(res) +
                     (r.out.empty() ? "" : "certificate: " + r.out + " (" + c.summary + ")\n"),
                 out);
  }
  return res.bounds.overflow_free ? 0 : 1;
}

} // namespace qmpc::cli
