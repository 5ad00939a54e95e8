#pragma once
// Writing an output file without ever leaving a half-written one: the text goes to a temporary
// file beside the target, which is renamed over it only when complete.

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qmpc::cli {

class output_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// Writes `text` to `path` atomically; throws output_error naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& text);

/// Writes the files (name -> content) into directory `dir`: all of them are written into a
/// temporary directory beside it, which then takes the place of `dir`. An existing `dir` is
/// replaced only when it is empty or holds an earlier report (a report.json); otherwise, and on
/// any failure, nothing at `dir` changes. Throws output_error naming the path.
void write_directory_atomically(const std::string& dir,
                                const std::vector<std::pair<std::string, std::string>>& files);

} // namespace qmpc::cli
