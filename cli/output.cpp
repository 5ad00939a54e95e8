#include "output.hpp"

#include <qmpc/verify/cancel.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

namespace qmpc::cli {

std::function<int(output_stage)> output_fault;

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw output_error(path + ": (output): " + what);
}
std::string why(int e) { return std::strerror(e); }
int fault(output_stage s) { return output_fault ? output_fault(s) : 0; }

/// All of `text` to `fd`, retrying interrupted and partial writes; 0 or the errno.
int write_all(int fd, std::string_view text) {
  if (const int e = fault(output_stage::write)) return e;
  const char* p = text.data();
  std::size_t n = text.size();
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return 0;
}

int flush_to_disk(int fd) {
  if (const int e = fault(output_stage::flush)) return e;
  return ::fsync(fd) == 0 ? 0 : errno;
}

/// fsync of a directory, so that a rename in it survives a power cut.
int sync_directory(const fs::path& dir) {
  if (const int e = fault(output_stage::sync_directory)) return e;
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int rc = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return rc;
}

fs::path directory_of(const fs::path& p) {
  return p.has_parent_path() ? p.parent_path() : fs::path(".");
}

fs::path temporary_beside(const fs::path& target, const char* suffix) {
  std::random_device rd;
  return directory_of(target) /
         (".qmpc-" + target.filename().string() + "." + std::to_string(rd()) + suffix);
}

/// What a path names once its symlinks are followed: the final path, and its status when it
/// exists.
struct resolved {
  fs::path path;
  bool exists = false;
  struct stat st {};
};

resolved resolve(const std::string& given) {
  fs::path p(given);
  for (int hops = 0; hops < 40; ++hops) {
    struct stat ls {};
    if (::lstat(p.c_str(), &ls) != 0) {
      if (errno == ENOENT) return {p, false, {}};
      fail(given, "cannot be examined (" + why(errno) + ")");
    }
    if (!S_ISLNK(ls.st_mode)) return {p, true, ls};
    std::error_code ec;
    const fs::path target = fs::read_symlink(p, ec);
    if (ec) fail(given, "the symbolic link cannot be read (" + ec.message() + ")");
    p = target.is_absolute() ? target : directory_of(p) / target;
  }
  fail(given, "too many levels of symbolic links");
}

/// A file in the target's directory that is removed unless it was renamed into place.
class temporary_file {
public:
  temporary_file(const std::string& shown, const fs::path& target, mode_t mode)
      : shown_(shown), path_(temporary_beside(target, ".tmp")) {
    if (const int e = fault(output_stage::create))
      fail(shown_, "expected a writable location (" + why(e) + ")");
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
    if (fd_ < 0) fail(shown_, "expected a writable location (" + why(errno) + ")");
  }
  ~temporary_file() {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_) ::unlink(path_.c_str());
  }
  temporary_file(const temporary_file&) = delete;
  temporary_file& operator=(const temporary_file&) = delete;

  [[nodiscard]] int fd() const { return fd_; }
  void write(std::string_view text) {
    if (const int e = write_all(fd_, text)) fail(shown_, "the write failed (" + why(e) + ")");
    if (const int e = flush_to_disk(fd_)) fail(shown_, "the flush to disk failed (" + why(e) + ")");
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail(shown_, "the write failed (" + why(errno) + ")");
  }
  /// Renames the file over `target`.
  void commit(const fs::path& target) {
    if (const int e = fault(output_stage::commit))
      fail(shown_, "the rename failed (" + why(e) + ")");
    verify::throw_if_cancelled(); // the last moment a stop leaves the earlier file as it was
    if (std::rename(path_.c_str(), target.c_str()) != 0)
      fail(shown_, "expected a writable file path (" + why(errno) + ")");
    committed_ = true;
  }

private:
  std::string shown_;
  fs::path path_;
  int fd_ = -1;
  bool committed_ = false;
};

void write_directly(const std::string& shown, const fs::path& p, std::string_view text) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) fail(shown, "expected a writable file (" + why(errno) + ")");
  const int e = write_all(fd, text);
  const int c = ::close(fd) == 0 ? 0 : errno;
  if (e != 0 || c != 0) fail(shown, "the write failed (" + why(e != 0 ? e : c) + ")");
}

void write_atomically(const std::string& shown, const resolved& r, std::string_view text) {
  // a new file gets the usual 0666 less the umask; a replaced one keeps its mode (and, for
  // root, its owner)
  temporary_file tmp(shown, r.path, r.exists ? static_cast<mode_t>(r.st.st_mode & 07777) : 0666);
  if (r.exists) {
    // the mode as it was (the umask applied at creation); the owner too where permitted: both
    // best effort, the text matters more
    if (::fchmod(tmp.fd(), r.st.st_mode & 07777) != 0) {
    }
    if (::geteuid() == 0 && ::fchown(tmp.fd(), r.st.st_uid, r.st.st_gid) != 0) {
    }
  }
  tmp.write(text);
  tmp.commit(r.path);
  if (const int e = sync_directory(directory_of(r.path)))
    fail(shown, "the flush of the directory failed (" + why(e) + ")");
}

bool is_standard_output(const std::string& path) {
  return path == "-" || path == "/dev/stdout" || path == "/dev/fd/1" || path == "/proc/self/fd/1";
}

} // namespace

namespace {
/// write_output's refusals, before anything is written: what `path` names, once resolved.
resolved output_target(const std::string& path) {
  if (path.empty()) fail(path, "expected a file path");
  const resolved r = resolve(path);
  if (r.exists) {
    const mode_t m = r.st.st_mode;
    if (S_ISDIR(m)) fail(path, "expected a file, found a directory (nothing was changed)");
    if (S_ISSOCK(m)) fail(path, "expected a file, found a socket (nothing was changed)");
    if (!S_ISREG(m) && !S_ISCHR(m) && !S_ISBLK(m) && !S_ISFIFO(m))
      fail(path, "expected a regular file (nothing was changed)");
  }
  return r;
}

/// That a new file (or a temporary one) can be made in `dir`.
void require_writable_directory(const std::string& shown, const fs::path& dir) {
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    fail(shown, "expected a writable location (" + why(errno) + ")");
}
} // namespace

void check_output(const std::string& path) {
  if (is_standard_output(path)) return;
  const resolved r = output_target(path);
  if (!r.exists || S_ISREG(r.st.st_mode)) require_writable_directory(path, directory_of(r.path));
}

void write_output(const std::string& path, std::string_view text, std::ostream& standard_output) {
  if (path.empty()) fail(path, "expected a file path");
  if (is_standard_output(path)) {
    standard_output.write(text.data(), static_cast<std::streamsize>(text.size()));
    standard_output.flush();
    if (!standard_output) {
      // through an fd_streambuf (the program's stdout) the reason is known
      const auto* fd_buf = dynamic_cast<const fd_streambuf*>(standard_output.rdbuf());
      const int why = fd_buf != nullptr ? fd_buf->error() : 0;
      throw output_error("(standard output): the write failed" +
                         (why != 0 ? " (" + std::string(std::strerror(why)) + ")" : std::string()));
    }
    return;
  }
  const resolved r = output_target(path);
  if (r.exists && !S_ISREG(r.st.st_mode)) return write_directly(path, r.path, text);
  write_atomically(path, r, text);
}

namespace {
/// write_directory's refusals, before anything is written: what `dir` names, once resolved.
resolved directory_target(const std::string& dir, const std::string& kind,
                          const std::string& marker) {
  fs::path given(dir);
  while (!given.empty() && given.filename().empty()) given = given.parent_path(); // "a/b/"
  if (given.empty()) fail(dir, "expected a directory path");
  const resolved r = resolve(given.string());
  if (r.exists) {
    if (!S_ISDIR(r.st.st_mode)) fail(dir, "expected a directory, found a file there");
    std::error_code ec;
    if (!fs::is_empty(r.path, ec) && !fs::exists(r.path / marker, ec))
      fail(dir, "expected an empty directory or an earlier " + kind + " (no " + marker +
                    " in it; nothing was changed)");
  }
  return r;
}
} // namespace

void check_output_directory(const std::string& dir, const std::string& kind,
                            const std::string& marker) {
  const resolved r = directory_target(dir, kind, marker);
  require_writable_directory(dir, directory_of(r.path));
}

void write_directory(const std::string& dir,
                     const std::vector<std::pair<std::string, std::string>>& files,
                     const std::string& kind, const std::string& marker) {
  const resolved r = directory_target(dir, kind, marker);
  const fs::path tmp = temporary_beside(r.path, ".tmp");
  struct remove_unless_committed {
    const fs::path& p;
    bool committed = false;
    ~remove_unless_committed() {
      std::error_code ignore;
      if (!committed) fs::remove_all(p, ignore);
    }
  } guard{tmp};
  if (const int e = fault(output_stage::create))
    fail(dir, "expected a writable location (" + why(e) + ")");
  if (::mkdir(tmp.c_str(), 0777) != 0)
    fail(dir, "expected a writable location (" + why(errno) + ")");
  std::vector<fs::path> subdirectories; // made under tmp, flushed with it
  for (const auto& [name, text] : files) {
    const fs::path f = tmp / name;
    if (f.parent_path() != tmp && !fs::exists(f.parent_path())) {
      std::error_code ec;
      fs::create_directories(f.parent_path(), ec);
      if (ec) fail(dir, "the write of " + name + " failed (" + ec.message() + ")");
      for (fs::path d = f.parent_path(); d != tmp; d = d.parent_path()) subdirectories.push_back(d);
    }
    const int fd = ::open(f.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) fail(dir, "the write of " + name + " failed (" + why(errno) + ")");
    int e = write_all(fd, text);
    if (e == 0) e = flush_to_disk(fd);
    if (::close(fd) != 0 && e == 0) e = errno;
    if (e != 0) fail(dir, "the write of " + name + " failed (" + why(e) + ")");
  }
  for (const fs::path& d : subdirectories)
    if (const int e = sync_directory(d)) fail(dir, "the flush to disk failed (" + why(e) + ")");
  if (const int e = sync_directory(tmp)) fail(dir, "the flush to disk failed (" + why(e) + ")");
  if (const int e = fault(output_stage::commit)) fail(dir, "the rename failed (" + why(e) + ")");
  verify::throw_if_cancelled(); // the last moment a stop leaves the earlier report as it was
  if (!r.exists) {
    if (std::rename(tmp.c_str(), r.path.c_str()) != 0)
      fail(dir, "expected a writable location (" + why(errno) + ")");
    guard.committed = true;
  } else if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, r.path.c_str(), RENAME_EXCHANGE) == 0) {
    // the two names exchanged in one step: `dir` holds the new report, tmp the earlier one,
    // which the guard removes
  } else if (errno == EINVAL || errno == ENOSYS) {
    // a file system without the exchange: the earlier report moves aside, the new one into place
    const fs::path old = temporary_beside(r.path, ".old");
    if (std::rename(r.path.c_str(), old.c_str()) != 0)
      fail(dir, "expected a replaceable directory (" + why(errno) + ")");
    if (std::rename(tmp.c_str(), r.path.c_str()) != 0) {
      const int e = errno;
      (void)std::rename(old.c_str(), r.path.c_str());
      fail(dir, "expected a writable location (" + why(e) + ")");
    }
    guard.committed = true;
    std::error_code ignore;
    fs::remove_all(old, ignore);
  } else {
    fail(dir, "expected a replaceable directory (" + why(errno) + ")");
  }
  if (const int e = sync_directory(directory_of(r.path)))
    fail(dir, "the flush of the directory failed (" + why(e) + ")");
}

// ---- fd_streambuf ----------------------------------------------------------------------------

bool fd_streambuf::write_all(const char* p, std::size_t n) {
  if (error_ != 0) return false;
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      error_ = errno;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

bool fd_streambuf::flush_buffer() {
  const auto n = static_cast<std::size_t>(pptr() - pbase());
  setp(buffer_, buffer_ + sizeof buffer_);
  return n == 0 || write_all(buffer_, n);
}

fd_streambuf::int_type fd_streambuf::overflow(int_type c) {
  if (!flush_buffer()) return traits_type::eof();
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  *pptr() = traits_type::to_char_type(c);
  pbump(1);
  return c;
}

std::streamsize fd_streambuf::xsputn(const char* s, std::streamsize n) {
  if (n >= epptr() - pptr()) { // larger than the room left: flush, then write through
    if (!flush_buffer() || !write_all(s, static_cast<std::size_t>(n))) return 0;
    return n;
  }
  std::memcpy(pptr(), s, static_cast<std::size_t>(n));
  pbump(static_cast<int>(n));
  return n;
}

} // namespace qmpc::cli
