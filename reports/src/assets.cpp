// The report's assets, included byte for byte by the assembler (.incbin) from QMPC_ASSET_DIR at
// build time; CMake rebuilds this file when an asset changes.

#include "assets.hpp"

#ifndef QMPC_ASSET_DIR
#error "QMPC_ASSET_DIR: the directory of the report's assets, set by reports/CMakeLists.txt"
#endif

// begin and end symbols of each asset in read-only data, hidden: not visible outside the program
asm(".pushsection .rodata\n"
    ".balign 16\n"
    ".globl qmpc_asset_report_css_begin\n.hidden qmpc_asset_report_css_begin\n"
    ".globl qmpc_asset_report_css_end\n.hidden qmpc_asset_report_css_end\n"
    "qmpc_asset_report_css_begin:\n"
    ".incbin \"" QMPC_ASSET_DIR "/report.css\"\n"
    "qmpc_asset_report_css_end:\n"
    ".balign 16\n"
    ".globl qmpc_asset_report_js_begin\n.hidden qmpc_asset_report_js_begin\n"
    ".globl qmpc_asset_report_js_end\n.hidden qmpc_asset_report_js_end\n"
    "qmpc_asset_report_js_begin:\n"
    ".incbin \"" QMPC_ASSET_DIR "/report.js\"\n"
    "qmpc_asset_report_js_end:\n"
    ".popsection\n");

extern "C" {
extern const char qmpc_asset_report_css_begin[];
extern const char qmpc_asset_report_css_end[];
extern const char qmpc_asset_report_js_begin[];
extern const char qmpc_asset_report_js_end[];
}

namespace qmpc::reports::assets {
namespace {
std::string_view between(const char* begin, const char* end) {
  return {begin, static_cast<std::size_t>(end - begin)};
}
} // namespace

std::string_view report_css() {
  return between(qmpc_asset_report_css_begin, qmpc_asset_report_css_end);
}
std::string_view report_js() {
  return between(qmpc_asset_report_js_begin, qmpc_asset_report_js_end);
}

} // namespace qmpc::reports::assets
