#include "runners.hpp"

#include <stdexcept>

namespace qmpc::verify {

const raw_array& controller_image::array(const std::string& name) const {
  for (const raw_array& a : data)
    if (a.name == name) return a;
  throw std::out_of_range("controller_image: no array named " + name);
}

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
