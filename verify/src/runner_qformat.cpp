// The runner of every Q format, through the run-time twin qvalue.

#include "runners.hpp"

#include <qmpc/verify/runner_impl.hpp>

namespace qmpc::verify::detail {

std::unique_ptr<controller_runner> make_qformat_runner(const controller_offline& off,
                                                       const scalar_spec& spec,
                                                       const runner_options& o) {
  return std::make_unique<runner_impl<qvalue, qformat_context>>(off, spec, o,
                                                                qformat_context(spec.format));
}

} // namespace qmpc::verify::detail
