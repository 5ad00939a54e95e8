// The online step, instantiated for the scalar types a microcontroller runs: built by the test
// suite with the cross compiler for Cortex-M0+, M3, M4F and M7 (and for the host, where the
// object's symbols are inspected). Nothing host-only may be reachable from here.

#include <qmpc/core/controller_step.hpp>
#include <qmpc/numerics/fixed.hpp>

namespace qmpc {

using q15_16 = fixed<15, 16>;
using q7_24_floor = fixed<7, 24, round_floor>;
using q7_8 = fixed<7, 8>;
using q3_12_even_wrap = fixed<3, 12, round_nearest_even, wrap>;

template controller_outcome<float> controller_step(const controller_view<float>&,
                                                   const controller_buffers<float>&, const float*,
                                                   const float*, no_trace&);
template controller_outcome<double> controller_step(const controller_view<double>&,
                                                    const controller_buffers<double>&,
                                                    const double*, const double*, no_trace&);
template controller_outcome<q15_16> controller_step(const controller_view<q15_16>&,
                                                    const controller_buffers<q15_16>&,
                                                    const q15_16*, const q15_16*, no_trace&);
template controller_outcome<q7_24_floor> controller_step(const controller_view<q7_24_floor>&,
                                                         const controller_buffers<q7_24_floor>&,
                                                         const q7_24_floor*, const q7_24_floor*,
                                                         no_trace&);
template controller_outcome<q7_8> controller_step(const controller_view<q7_8>&,
                                                  const controller_buffers<q7_8>&, const q7_8*,
                                                  const q7_8*, no_trace&);
template controller_outcome<q3_12_even_wrap>
controller_step(const controller_view<q3_12_even_wrap>&, const controller_buffers<q3_12_even_wrap>&,
                const q3_12_even_wrap*, const q3_12_even_wrap*, no_trace&);

} // namespace qmpc
