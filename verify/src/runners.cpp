#include "runners.hpp"

namespace qmpc::verify {

std::unique_ptr<controller_runner>
make_runner(const scalar_spec& spec, const controller_offline& off, const runner_options& options) {
  switch (spec.kind) {
  case scalar_spec::family::f64: return detail::make_f64_runner(off, spec, options);
  case scalar_spec::family::f32: return detail::make_f32_runner(off, spec, options);
  case scalar_spec::family::f16: return detail::make_f16_runner(off, spec, options);
  case scalar_spec::family::bf16: return detail::make_bf16_runner(off, spec, options);
  case scalar_spec::family::mp50: return detail::make_mp50_runner(off, spec, options);
  case scalar_spec::family::fixed: return detail::make_qformat_runner(off, spec, options);
  }
  throw scalar_name_error("unknown scalar family");
}

} // namespace qmpc::verify
