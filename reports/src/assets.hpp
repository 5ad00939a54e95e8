#pragma once
// The files index.html carries inline, compiled into the program (reports/assets/), so that a
// report needs no file of the source tree at run time.

#include <string_view>

namespace qmpc::reports::assets {

std::string_view report_css(); ///< reports/assets/report.css
std::string_view report_js();  ///< reports/assets/report.js: draws the plots

} // namespace qmpc::reports::assets
