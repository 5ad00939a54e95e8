#pragma once
// A one-line progress bar on a terminal, redrawn in place.

#include <cstddef>
#include <ostream>
#include <string>

namespace qmpc::cli {

class progress_bar {
public:
  progress_bar(std::ostream* out, std::string label) : out_(out), label_(std::move(label)) {}
  void operator()(std::size_t done, std::size_t total) const {
    if (out_ == nullptr || total == 0) return;
    constexpr std::size_t width = 30;
    const std::size_t filled = done * width / total;
    *out_ << "\r" << label_ << ": [" << std::string(filled, '#') << std::string(width - filled, '.')
          << "] " << done << "/" << total << " runs" << (done == total ? "\n" : "") << std::flush;
  }

private:
  std::ostream* out_;
  std::string label_;
};

} // namespace qmpc::cli
