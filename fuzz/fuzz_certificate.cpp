// Fuzzes the range certificate's soundness: the input picks a point of the built-in quadcopter
// scenario's envelope (two bytes per coordinate: 0 and 0xffff are the box's ends, anything else
// a grid point inside) and one of the formats whose dual bound closes (three Q formats, f32 and
// f64); the controller step runs there with every value traced and must stay inside the
// certified bound of its quantity and entry.

#include "support/certified_step.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace {

qmpc::test::certified_step& step_in(std::size_t which) {
  static const qmpc::scenario sc = qmpc::load_scenario(QMPC_FUZZ_CERTIFY_SCENARIO);
  static std::unique_ptr<qmpc::test::certified_step> steps[3];
  // q15.16 rests on the semidefinite argument, the others on the entrywise one
  static const char* const formats[3] = {"q12.19", "q31.32", "q15.16"};
  if (!steps[which])
    steps[which] =
        std::make_unique<qmpc::test::certified_step>(sc, qmpc::test::format_named(formats[which]));
  return *steps[which];
}

template <class T>
qmpc::test::certified_float_step<T>& float_step(const char* name) {
  static const qmpc::scenario sc = qmpc::load_scenario(QMPC_FUZZ_CERTIFY_SCENARIO);
  static qmpc::test::certified_float_step<T> step(sc, name);
  return step;
}

// fractions of each box from two bytes a coordinate (0 and 0xffff: the ends)
std::vector<double> fractions(const std::uint8_t* data, std::size_t size, std::size_t n) {
  std::vector<double> t;
  for (std::size_t k = 0, at = 1; k < n; ++k, at += 2) {
    unsigned word = 0;
    if (at + 1 < size) word = static_cast<unsigned>(data[at] << 8U | data[at + 1]);
    t.push_back(static_cast<double>(word) / 65535.0);
  }
  return t;
}

void fail_if(const std::string& bad) {
  if (bad.empty()) return;
  std::fprintf(stderr, "certified bound broken: %s\n", bad.c_str());
  std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const unsigned which = data[0] % 5U;
  if (which == 3) {
    auto& c = float_step<float>("f32");
    fail_if(c.run(fractions(data, size, c.inputs())));
    return 0;
  }
  if (which == 4) {
    auto& c = float_step<double>("f64");
    fail_if(c.run(fractions(data, size, c.inputs())));
    return 0;
  }
  qmpc::test::certified_step& c = step_in(which);
  const auto box = c.boxes();
  std::vector<std::int64_t> v;
  std::size_t at = 1;
  for (const auto& [lo, hi] : box) {
    unsigned word = 0;
    if (at + 1 < size) word = static_cast<unsigned>(data[at] << 8U | data[at + 1]);
    at += 2;
    const auto span = static_cast<std::uint64_t>(hi - lo);
    if (word == 0)
      v.push_back(lo);
    else if (word == 0xffffU)
      v.push_back(hi);
    else
      v.push_back(lo + static_cast<std::int64_t>((static_cast<std::uint64_t>(word) * 2654435761U) %
                                                 (span + 1)));
  }
  fail_if(c.run_flat(v));
  return 0;
}
