#pragma once
// Writing an output file without ever leaving a half-written one: the text goes to a temporary
// file beside the target, which is renamed over it only when complete.

#include <stdexcept>
#include <string>

namespace qmpc::cli {

class output_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// Writes `text` to `path` atomically; throws output_error naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& text);

} // namespace qmpc::cli
