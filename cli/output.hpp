#pragma once
// The one output module of the commands that write: never a half-written file, never a device,
// FIFO or symlink replaced by a regular file, never a failed write reported as success.
//
// write_output(PATH, text):
//  - a regular file, or a name that does not exist yet, is replaced atomically: the text goes
//    to a temporary file in the same directory, which is flushed to disk (fsync) and renamed over
//    the target, and the directory is flushed too; the mode of the file it replaces is kept;
//  - a symlink is followed, and its target is replaced the same way (the link stays a link);
//  - a device, a FIFO, "-" and /dev/stdout are written to directly, without rename;
//  - anything else (a directory, a socket) is refused, and nothing is changed.
// write_directory(DIR, files) writes a report directory whole or not at all.
//
// Every failure is an output_error whose message is one line: "PATH: (output): why".

#include <cerrno>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <streambuf>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qmpc::cli {

class output_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// The refusals of write_output(path, ...), before any work: output_error when `path` names a
/// directory, a socket or another file that would be refused, or lies in a directory where no
/// file can be made. Writes nothing.
void check_output(const std::string& path);

/// Writes `text` to `path` as the header says; "-" and /dev/stdout go to `standard_output`.
void write_output(const std::string& path, std::string_view text, std::ostream& standard_output);

/// The refusals of write_directory(dir, ..., kind, marker), before any work (see check_output).
void check_output_directory(const std::string& dir, const std::string& kind,
                            const std::string& marker);

/// Writes the files (name -> content) as directory `dir`: all of them go into a temporary
/// directory beside it, each flushed to disk, which then takes the place of `dir` in one step
/// (an exchange of the two names, so that `dir` is never missing), and the parent is flushed.
/// An existing `dir` (or the directory a symlink names) is replaced only when it is empty or
/// holds an earlier output of the same kind (one with the file `marker` in it);
/// otherwise, and on any failure, nothing at `dir` changes and no temporary is left. Names may
/// hold subdirectories ("include/qmpc/core/x.hpp").
void write_directory(const std::string& dir,
                     const std::vector<std::pair<std::string, std::string>>& files,
                     const std::string& kind = "report", const std::string& marker = "report.json");

/// The stages of a write, for tests that fail or interrupt one of them on purpose.
enum class output_stage { create, write, flush, commit, sync_directory };

/// A test seam: when set, called at each stage; returning an errno value other than 0 makes
/// that stage fail with it. Not set in the program.
extern std::function<int(output_stage)> output_fault;

/// A stream buffer over a file descriptor that writes with write(2), retries interrupted and
/// partial writes, and remembers the first error (ENOSPC, EPIPE, ...). The program's standard
/// output and error go through it, so that a failed write is noticed.
class fd_streambuf : public std::streambuf {
public:
  explicit fd_streambuf(int fd) : fd_(fd) { setp(buffer_, buffer_ + sizeof buffer_); }
  ~fd_streambuf() override { (void)flush_buffer(); }
  fd_streambuf(const fd_streambuf&) = delete;
  fd_streambuf& operator=(const fd_streambuf&) = delete;
  /// The errno of the first failed write, 0 when every write succeeded.
  [[nodiscard]] int error() const { return error_; }

protected:
  int_type overflow(int_type c) override;
  int sync() override { return flush_buffer() ? 0 : -1; }
  std::streamsize xsputn(const char* s, std::streamsize n) override;

private:
  bool flush_buffer();
  bool write_all(const char* p, std::size_t n);
  int fd_;
  int error_ = 0;
  char buffer_[8192];
};

} // namespace qmpc::cli
