// The runner of the 50-digit reference type, mp50.

#include "runners.hpp"

#include <qmpc/verify/runner_impl.hpp>

namespace qmpc::verify::detail {

std::unique_ptr<controller_runner>
make_mp50_runner(const controller_offline& off, const scalar_spec& spec, const runner_options& o) {
  return std::make_unique<runner_impl<reference>>(off, spec, o);
}

} // namespace qmpc::verify::detail
