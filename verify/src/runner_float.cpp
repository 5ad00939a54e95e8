// Runners of the native binary floats, f64 and f32.

#include "runners.hpp"

#include <qmpc/verify/runner_impl.hpp>

namespace qmpc::verify::detail {

std::unique_ptr<controller_runner>
make_f64_runner(const controller_offline& off, const scalar_spec& spec, const runner_options& o) {
  return std::make_unique<runner_impl<double>>(off, spec, o);
}

std::unique_ptr<controller_runner>
make_f32_runner(const controller_offline& off, const scalar_spec& spec, const runner_options& o) {
  return std::make_unique<runner_impl<float>>(off, spec, o);
}

} // namespace qmpc::verify::detail
