// qmpc export: the controller's data as constant arrays of the exact rounded values, and the
// documented entry point around the templated step.

#include "embedded.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/target/export.hpp>

#include <fmt/format.h>

#include <bit>
#include <cstdint>
#include <cstring>

#ifndef QMPC_VERSION
#error "QMPC_VERSION is set by the build"
#endif

namespace qmpc::target {
namespace {

const char* rounding_tag(rounding_mode r) {
  switch (r) {
  case rounding_mode::floor: return "qmpc::round_floor";
  case rounding_mode::nearest: return "qmpc::round_nearest";
  case rounding_mode::even: return "qmpc::round_nearest_even";
  }
  return "?";
}

std::string values(const scalar_spec& spec, const std::vector<std::int64_t>& bits, int cols) {
  std::string out;
  for (std::size_t i = 0; i < bits.size(); ++i) {
    const bool row_start = cols > 0 && i % static_cast<std::size_t>(cols) == 0;
    out += i == 0 ? "\n    " : (row_start ? ",\n    " : ", ");
    out += value_literal(spec, bits[i]);
  }
  return out;
}

std::string array_definition(const scalar_spec& spec, const verify::raw_array& a) {
  const std::string shape =
      a.cols == 1 ? fmt::format("{}", a.rows) : fmt::format("{} x {}, row-major", a.rows, a.cols);
  if (a.bits.empty())
    return fmt::format("// {}: {} (empty)\ninline constexpr const scalar* {} = nullptr;\n", a.name,
                       shape, a.name);
  return fmt::format("// {}: {}\ninline constexpr scalar {}[{}] = {{{}}};\n", a.name, shape, a.name,
                     a.bits.size(), values(spec, a.bits, a.cols));
}

constexpr const char* usage =
    R"(// Use (C++20; no heap, no exceptions, no RTTI; the standard library's headers only):
//   compile with -I <this directory>/include -ffp-contract=off (the host verified the step
//   without contraction of a*b+c into fused multiply-adds, which would change its bits);
//
//   #include "qmpc_controller.hpp"
//   static qmpc_controller::controller mpc;            // state and buffers, static storage
//   mpc.reset(xm_prev, u_prev);                        // once: xm(-1) (n values), u(-1) (p)
//   every sample:
//     const auto outcome = mpc.step(xm, r);            // xm(k): n values, r(k): q values
//     apply mpc.u;                                     // u(k): p values
//     outcome.status: unconstrained_optimal, converged or budget_exhausted (the sweep budget
//     ran out: the move is the budget's answer, not the optimum), outcome.sweeps.
//   Values are in the type `scalar`; for a Q format make them with scalar::from_double (host)
//   or from_raw (raw integers). Of the move sequence mpc.dU the step computes the first p
//   entries, the moves it applies; set the view's dU_entries to 0 to compute all nu.
)";

} // namespace

std::string value_literal(const scalar_spec& spec, std::int64_t raw, const std::string& raw_maker) {
  switch (spec.kind) {
  case scalar_spec::family::f32: {
    const float f = std::bit_cast<float>(static_cast<std::uint32_t>(raw));
    return fmt::format("{:a}f", f);
  }
  case scalar_spec::family::f64: return fmt::format("{:a}", std::bit_cast<double>(raw));
  default: break;
  }
  // the most negative raw value has no literal of its own type: spell it as (min + 1) - 1
  if (raw == -(std::int64_t{1} << (storage_bits(spec) - 1)))
    return fmt::format("{}({} - 1)", raw_maker, raw + 1);
  return fmt::format("{}({})", raw_maker, raw);
}

std::string target_type(const scalar_spec& spec) {
  switch (spec.kind) {
  case scalar_spec::family::f64: return "double";
  case scalar_spec::family::f32: return "float";
  case scalar_spec::family::f16:
  case scalar_spec::family::bf16:
    throw export_error(spec.canonical_name() +
                       ": no Cortex-M up to the M7 computes in 16-bit floating point (the host "
                       "runs it as Eigen's software type); use f32 or a Q format");
  case scalar_spec::family::mp50:
    throw export_error("mp50: the 50-digit reference is host-only (MPFR); use f64 or f32");
  case scalar_spec::family::fixed: break;
  }
  const qformat& f = spec.format;
  if (f.storage_bits() > 32)
    throw export_error(spec.canonical_name() +
                       ": a Q format of 64-bit storage needs a 128-bit product, which 32-bit "
                       "ARM lacks; use a format of at most 32 bits");
  if (f.overflow == overflow_mode::checked)
    throw export_error(spec.canonical_name() +
                       ": checked overflow is the host's test policy (it records every overflow); "
                       "a target runs :saturate, which gives the same bits");
  return fmt::format("qmpc::fixed<{}, {}, {}, {}>", f.integer_bits, f.fraction_bits,
                     rounding_tag(f.rounding),
                     f.overflow == overflow_mode::wrap ? "qmpc::wrap" : "qmpc::saturate");
}

int storage_bits(const scalar_spec& spec) {
  switch (spec.kind) {
  case scalar_spec::family::f64: return 64;
  case scalar_spec::family::f32: return 32;
  case scalar_spec::family::f16:
  case scalar_spec::family::bf16: return 16;
  case scalar_spec::family::mp50: return 64;
  case scalar_spec::family::fixed: return spec.format.storage_bits();
  }
  return 64;
}

std::uint64_t storage_of(const scalar_spec& spec, std::int64_t raw) {
  const int bits = storage_bits(spec);
  const auto u = static_cast<std::uint64_t>(raw);
  return bits == 64 ? u : u & ((std::uint64_t{1} << bits) - 1);
}

std::string controller_header(const verify::controller_image& im, const scalar_spec& spec,
                              const std::string& origin) {
  const std::string type = target_type(spec);
  const step_dims& d = im.dims;
  std::string h = fmt::format(
      "// qmpc_controller.hpp: {}.\n"
      "// Generated by qmpc {}; do not edit. The offline data below are the exact values qmpc's\n"
      "// host verification rounded into the type: a target running this step computes, bit for\n"
      "// bit, what `qmpc check` judged in {}.\n//\n{}\n#pragma once\n\n",
      origin, QMPC_VERSION, spec.canonical_name(), usage);
  h += "#include <qmpc/core/controller_step.hpp>\n";
  if (spec.kind == scalar_spec::family::fixed) h += "#include <qmpc/numerics/fixed.hpp>\n";
  h += "\nnamespace qmpc_controller {\n\n";
  h += fmt::format("using scalar = {};\n", type);
  h +=
      fmt::format("inline constexpr const char* representation = \"{}\";\n", spec.canonical_name());
  h += fmt::format("// n plant states, q outputs (and references), p inputs, nu = Nc p moves, m "
                   "constraint rows\ninline constexpr int n = {}, q = {}, p = {}, nu = {}, m = "
                   "{};\n\n",
                   d.n, d.q, d.p, d.nu, d.m);
  h += fmt::format("inline constexpr bool polish = {}; // solver.polish_rounds > 0\n\n",
                   im.polish_rounds > 0);
  h += "namespace data {\n";
  if (spec.kind == scalar_spec::family::fixed)
    h +=
        "constexpr scalar raw(long long r) { return scalar::from_raw(static_cast<scalar::rep>(r)); "
        "}\n";
  // two-sided rows without the polish sweep the pairs' dual Hessian alone: T stays on the host
  const bool tdual_unused = !im.partner.empty() && im.polish_rounds == 0;
  for (const verify::raw_array& a : im.data)
    if (!(tdual_unused && a.name == "Tdual")) h += array_definition(spec, a);
  h += fmt::format("inline constexpr scalar tolerance = {};\n", value_literal(spec, im.tolerance));
  h += fmt::format("inline constexpr scalar lambda_guard = {};\n",
                   value_literal(spec, im.lambda_guard));
  h += fmt::format("inline constexpr scalar omega = {};\n", value_literal(spec, im.omega));
  h += fmt::format("inline constexpr scalar kkt_tolerance = {};\n",
                   value_literal(spec, im.kkt_tolerance));
  h += fmt::format("inline constexpr scalar polish_pivot = {};\n",
                   value_literal(spec, im.polish_pivot));
  if (!im.shift_from.empty()) {
    h += "inline constexpr int shift_from[] = {";
    for (std::size_t i = 0; i < im.shift_from.size(); ++i)
      h += fmt::format("{}{}", i ? ", " : "", im.shift_from[i]);
    h += "};\n";
  }
  if (!im.partner.empty()) {
    const auto int_array = [&](const char* name, const std::vector<int>& v) {
      h += fmt::format("inline constexpr int {}[] = {{", name);
      for (std::size_t i = 0; i < v.size(); ++i) h += fmt::format("{}{}", i ? ", " : "", v[i]);
      h += "};\n";
    };
    int_array("partner", im.partner);
    int_array("pair_rows", im.pair_rows);
    int_array("pair_of", im.pair_of);
  }
  h += "} // namespace data\n\n";
  h += fmt::format(
      "// the offline data as the step reads them; {} sweeps at most\n"
      "inline constexpr qmpc::controller_view<scalar> view{{\n"
      "    {{{{n, q, p, nu, m}}, data::Kx, data::Kr, data::M, data::g0, data::Gu, data::Gx,\n"
      "     {}, data::neg_diag, data::inv_diag, data::EinvMt, data::tolerance, {},\n"
      "     qmpc::dual_update::{}, /* relaxed */ {}, data::omega, qmpc::stop_rule::{},\n"
      "     data::kkt_tolerance, data::lambda_guard, /* partner */ {},\n"
      "     /* pair_rows, pair_of, pair_T, pairs */ {},\n"
      "     /* polish_rounds */ {}, data::polish_pivot,\n"
      "     /* dU_entries: the moves the controller applies */ p}},\n"
      "    data::Cm, data::du_lo, data::du_hi, data::u_lo, data::u_hi,\n"
      "    /* warm_start */ {}, /* project_applied_move */ {}, /* shift_from */ {}}};\n\n",
      im.max_sweeps,
      tdual_unused ? "/* Tdual: the pairs' alone are read */ nullptr" : "data::Tdual",
      im.max_sweeps, to_string(im.update), im.relaxed, to_string(im.stop),
      im.partner.empty() ? "nullptr" : "data::partner",
      im.partner.empty()
          ? "nullptr, nullptr, nullptr, 0"
          : fmt::format("data::pair_rows, data::pair_of, data::pair_T, {}", im.pair_rows.size()),
      im.polish_rounds, im.warm_start, im.project_applied_move,
      im.shift_from.empty() ? "nullptr" : "data::shift_from");
  if (im.partner.empty()) // the step without the two-sided rows' code (a remedy)
    h += "// no two-sided rows: the step leaves their code out\n"
         "inline constexpr qmpc::step_rows rows = qmpc::step_rows::seed_only;\n"
         "static_assert(view.solver.partner == nullptr, \"step_rows::seed_only: no two-sided "
         "rows\");\n\n";
  else
    h += "inline constexpr qmpc::step_rows rows = qmpc::step_rows::any; // two-sided rows\n\n";
  h += R"(constexpr int at_least_one(int k) { return k > 0 ? k : 1; }

/// The controller's state and buffers (static storage; nothing is allocated).
struct controller {
  scalar x[n + q]{};                    // augmented state [xm(k) - xm(k-1); Cm xm(k)]
  scalar xm_prev[at_least_one(n)]{};    // xm(k-1)
  scalar u_prev[at_least_one(p)]{};     // u(k-1)
  scalar u[at_least_one(p)]{};          // u(k), to apply
  scalar du[at_least_one(p)]{};         // du(k) = u(k) - u(k-1)
  scalar x_unc[at_least_one(nu)]{};     // the unconstrained optimum -E^-1 F
  scalar K[at_least_one(m)]{};          // gamma + M E^-1 F
  scalar lambda[at_least_one(m)]{};     // the multipliers (kept for a warm start)
  qmpc::scalar_traits<scalar>::accumulator g[at_least_one(m)]{}; // T lambda, kept by the sweeps
  scalar dU[at_least_one(nu)]{};        // the move sequence: the step computes its first p
                                        // entries, the moves it applies (view's dU_entries)
  // the polish's factor, solves and slacks, its rows (guess, active set, next guess, marks) and its
  // slack sums: polish_work_size + 4 * polish_rows_size + m * sizeof(accumulator) bytes, used with
  // solver.polish_rounds > 0
  scalar polish_work[polish ? qmpc::polish_work_size({n, q, p, nu, m}) : 1]{};
  int polish_rows[polish ? qmpc::polish_rows_size({n, q, p, nu, m}) : 1]{};
  qmpc::scalar_traits<scalar>::accumulator polish_sums[polish ? at_least_one(m) : 1]{};

  /// Starts from plant state xm(-1) and input u(-1); the multipliers start at zero.
  void reset(const scalar* xm_prev0, const scalar* u_prev0) {
    for (int i = 0; i < n; ++i) xm_prev[i] = xm_prev0[i];
    for (int j = 0; j < p; ++j) u_prev[j] = u_prev0[j];
    for (int i = 0; i < m; ++i) lambda[i] = scalar(0);
  }

  /// One sample: the measured plant state xm(k) and the reference r(k) in; u(k) in `u`.
  qmpc::controller_outcome<scalar> step(const scalar* xm, const scalar* r) {
    const qmpc::hildreth_buffers<scalar> solver{x_unc, K,           lambda,      g,
                                                dU,    polish_work, polish_rows, polish_sums};
    const qmpc::controller_buffers<scalar> b{solver, x, xm_prev, u_prev, u, du};
    return qmpc::controller_step<scalar, rows>(view, b, xm, r);
  }
};

} // namespace qmpc_controller
)";
  return h;
}

std::vector<export_file> export_controller(const scenario& sc, const scalar_spec& spec) {
  (void)target_type(spec); // refuses what a target cannot run before any work
  const controller_offline off = prepare_controller(sc.problem);
  const auto runner = verify::make_runner(spec, off, {false, false});
  const std::string origin = fmt::format("the MPC of {} in {}", sc.file, spec.canonical_name());
  std::vector<export_file> files = portable_headers();
  files.insert(files.begin(),
               {"qmpc_controller.hpp", controller_header(runner->image(), spec, origin)});
  files.push_back(
      {"README.md",
       fmt::format("# {}\n\nGenerated by qmpc {}. `qmpc_controller.hpp` holds the offline data "
                   "and the entry point (its first lines say how to use it); `include/` holds "
                   "the portable headers of the step it calls. Add `-I include` and "
                   "`-ffp-contract=off` to the firmware's C++20 flags.\n",
                   origin, QMPC_VERSION)});
  return files;
}

} // namespace qmpc::target
