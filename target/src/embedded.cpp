// The files a target build needs from qmpc's own sources, included byte for byte by the assembler
// (.incbin) from QMPC_SOURCE_DIR at build time, so that `qmpc export` and the cost measurement
// work from an installed program: the portable headers of the step and the measurement's main.
// CMake rebuilds this file when one of them changes.

#include "embedded.hpp"

#ifndef QMPC_SOURCE_DIR
#error "QMPC_SOURCE_DIR: the source tree, set by target/CMakeLists.txt"
#endif

#define QMPC_EMBED(symbol, path)                                                                   \
  ".balign 16\n"                                                                                   \
  ".globl " #symbol "_begin\n.hidden " #symbol "_begin\n"                                          \
  ".globl " #symbol "_end\n.hidden " #symbol "_end\n" #symbol "_begin:\n"                          \
  ".incbin \"" QMPC_SOURCE_DIR "/" path "\"\n" #symbol "_end:\n"

asm(".pushsection .rodata\n" QMPC_EMBED(qmpc_embed_controller_step,
                                        "core/include/qmpc/core/controller_step.hpp")
        QMPC_EMBED(qmpc_embed_hildreth_step, "core/include/qmpc/core/hildreth_step.hpp")
            QMPC_EMBED(qmpc_embed_quantity, "core/include/qmpc/core/quantity.hpp")
                QMPC_EMBED(qmpc_embed_step_options, "core/include/qmpc/core/step_options.hpp")
                    QMPC_EMBED(qmpc_embed_scalar_traits,
                               "numerics/include/qmpc/numerics/scalar_traits.hpp")
                        QMPC_EMBED(qmpc_embed_fixed, "numerics/include/qmpc/numerics/fixed.hpp")
                            QMPC_EMBED(qmpc_embed_fixed_arith,
                                       "numerics/include/qmpc/numerics/fixed_arith.hpp")
                                QMPC_EMBED(qmpc_embed_measure_main,
                                           "target/measure/measure_main.cpp") ".popsection\n");

extern "C" {
#define QMPC_DECLARE(symbol)                                                                       \
  extern const char symbol##_begin[];                                                              \
  extern const char symbol##_end[];
QMPC_DECLARE(qmpc_embed_controller_step)
QMPC_DECLARE(qmpc_embed_hildreth_step)
QMPC_DECLARE(qmpc_embed_quantity)
QMPC_DECLARE(qmpc_embed_step_options)
QMPC_DECLARE(qmpc_embed_scalar_traits)
QMPC_DECLARE(qmpc_embed_fixed)
QMPC_DECLARE(qmpc_embed_fixed_arith)
QMPC_DECLARE(qmpc_embed_measure_main)
}

namespace qmpc::target {
namespace {
std::string text(const char* begin, const char* end) {
  return {begin, static_cast<std::size_t>(end - begin)};
}
} // namespace

std::vector<export_file> portable_headers() {
  return {
      {"include/qmpc/core/controller_step.hpp",
       text(qmpc_embed_controller_step_begin, qmpc_embed_controller_step_end)},
      {"include/qmpc/core/hildreth_step.hpp",
       text(qmpc_embed_hildreth_step_begin, qmpc_embed_hildreth_step_end)},
      {"include/qmpc/core/quantity.hpp", text(qmpc_embed_quantity_begin, qmpc_embed_quantity_end)},
      {"include/qmpc/core/step_options.hpp",
       text(qmpc_embed_step_options_begin, qmpc_embed_step_options_end)},
      {"include/qmpc/numerics/scalar_traits.hpp",
       text(qmpc_embed_scalar_traits_begin, qmpc_embed_scalar_traits_end)},
      {"include/qmpc/numerics/fixed.hpp", text(qmpc_embed_fixed_begin, qmpc_embed_fixed_end)},
      {"include/qmpc/numerics/fixed_arith.hpp",
       text(qmpc_embed_fixed_arith_begin, qmpc_embed_fixed_arith_end)},
  };
}

std::string measure_main_source() {
  return text(qmpc_embed_measure_main_begin, qmpc_embed_measure_main_end);
}

} // namespace qmpc::target
