#include "support/typed_runner.hpp"

#include <qmpc/core/closed_loop.hpp>
#include <qmpc/numerics/builtin_formats.hpp>
#include <qmpc/verify/runner_impl.hpp>

#include <gtest/gtest.h>

#include <stdexcept>

namespace qmpc::test {

namespace {

template <class... Ts>
std::unique_ptr<verify::controller_runner> first_named(type_list<Ts...>, const scalar_spec& spec,
                                                       const controller_offline& off,
                                                       const verify::runner_options& options) {
  std::unique_ptr<verify::controller_runner> out;
  const std::string name = spec.canonical_name();
  ((out == nullptr && name == Ts::format_name()
        ? (void)(out = std::make_unique<verify::runner_impl<Ts>>(off, spec, options))
        : (void)0),
   ...);
  return out;
}

} // namespace

std::unique_ptr<verify::controller_runner>
make_typed_runner(const scalar_spec& spec, const controller_offline& off,
                  const verify::runner_options& options) {
  auto out = first_named(builtin_formats_with<counted_events>{}, spec, off, options);
  if (out == nullptr)
    throw std::invalid_argument("make_typed_runner: " + spec.canonical_name() +
                                " is not a built-in format");
  return out;
}

int same_loops(const scenario& sc, verify::controller_runner& a_run,
               verify::controller_runner& b_run, const std::string& what) {
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  const vector<reference> xm_prev = matrix_cast<reference>(setup.xm_prev);
  const vector<reference> u_prev = matrix_cast<reference>(setup.u_prev);
  const vector<reference> r = matrix_cast<reference>(setup.reference);
  a_run.start(xm_prev, u_prev, r);
  b_run.start(xm_prev, u_prev, r);
  int same = 0;
  verify::step_record a, b;
  run_plant_loop<reference>(
      sc.problem, setup,
      [&](int k, const vector<reference>& xm, const vector<reference>&, const vector<reference>&) {
        a_run.step(xm, a);
        b_run.step(xm, b);
        const bool equal = a.dU == b.dU && a.lambda == b.lambda && a.u == b.u && a.du == b.du &&
                           a.sweeps == b.sweeps && a.status == b.status &&
                           a.polished == b.polished && a.last_dlambda2 == b.last_dlambda2 &&
                           a.projection_distance == b.projection_distance &&
                           a.dlambda2 == b.dlambda2 &&
                           a.active_fingerprint == b.active_fingerprint && a.events == b.events;
        if (equal) {
          ++same;
        } else {
          ADD_FAILURE() << what << ": step " << k << " differs (sweeps " << a.sweeps << " vs "
                        << b.sweeps << ", status " << to_string(a.status) << " vs "
                        << to_string(b.status) << ")";
        }
        return a.u; // both loops see the same plant only while they agree
      });
  return same;
}

} // namespace qmpc::test
