#pragma once
// The runner factories, one per translation unit so that each scalar type compiles on its own.

#include <qmpc/verify/runner.hpp>

namespace qmpc::verify::detail {

std::unique_ptr<controller_runner> make_f64_runner(const controller_offline&, const scalar_spec&,
                                                   const runner_options&);
std::unique_ptr<controller_runner> make_f32_runner(const controller_offline&, const scalar_spec&,
                                                   const runner_options&);
std::unique_ptr<controller_runner> make_f16_runner(const controller_offline&, const scalar_spec&,
                                                   const runner_options&);
std::unique_ptr<controller_runner> make_bf16_runner(const controller_offline&, const scalar_spec&,
                                                    const runner_options&);
std::unique_ptr<controller_runner> make_mp50_runner(const controller_offline&, const scalar_spec&,
                                                    const runner_options&);
std::unique_ptr<controller_runner> make_qformat_runner(const controller_offline&,
                                                       const scalar_spec&, const runner_options&);

} // namespace qmpc::verify::detail
