// Runners of Eigen's narrow floats, f16 and bf16 (arithmetic in float, rounded back each time).

#include "runners.hpp"

#include <qmpc/numerics/eigen.hpp>
#include <qmpc/verify/runner_impl.hpp>

namespace qmpc::verify::detail {

std::unique_ptr<controller_runner>
make_f16_runner(const controller_offline& off, const scalar_spec& spec, const runner_options& o) {
  return std::make_unique<runner_impl<Eigen::half>>(off, spec, o);
}

std::unique_ptr<controller_runner>
make_bf16_runner(const controller_offline& off, const scalar_spec& spec, const runner_options& o) {
  return std::make_unique<runner_impl<Eigen::bfloat16>>(off, spec, o);
}

} // namespace qmpc::verify::detail
