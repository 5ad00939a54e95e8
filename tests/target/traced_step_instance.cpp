// The negative control of the symbol check: the same step with the verifier's trace and counted
// events. check_symbols.cmake must refuse this object (it reads thread-local event counters and
// records into the verifier), which shows the check can fail.

#include <qmpc/verify/runner_impl.hpp>

namespace qmpc {

using traced = counted_fixed<15, 16>;

template controller_outcome<traced> controller_step(const controller_view<traced>&,
                                                    const controller_buffers<traced>&,
                                                    const traced*, const traced*,
                                                    verify::recording_trace<traced>&);

} // namespace qmpc
