// The qmpc program as a separate process, where the operating system decides what happens: a
// full device given as --output or as standard output, a closed pipe, a symlink, a FIFO read by
// another process, a directory, and SIGINT/SIGTERM at any moment of a report. Afterwards the
// device is still a device, the earlier output is whole or the new one complete, the exit status
// is the documented one, and no temporary is left.
//
// The device cases need a device node of their own (mknod of major 1, minor 7, the kernel's
// "full" device, in the test's directory; /dev/full itself is never touched). Where this process
// may not make one, or the file system does not honour device nodes, the case says so and skips.

#include "qmpc_test_paths.hpp"
#include "support/read.hpp"
#include "support/scenario_files.hpp"
#include "support/test_dir.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace qmpc::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

/// How a child ended: its exit code, or the signal that ended it.
struct ended {
  std::optional<int> code;
  std::optional<int> signal;
  std::string err;
};

std::ostream& operator<<(std::ostream& os, const ended& e) {
  if (e.code) os << "exit " << *e.code;
  if (e.signal) os << "signal " << *e.signal;
  return os << ", stderr: " << e.err;
}

class Program : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fresh_test_dir("program");
    fs::create_directories(dir_ / "work");
    fs::create_directories(dir_ / "captured");
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// The directory the outputs go to; captured stdout and stderr live elsewhere.
  fs::path work(const std::string& name = "") const { return dir_ / "work" / name; }

  /// Starts qmpc with `args`. Standard output goes to `out_fd` (a file of its own when -1),
  /// standard error to a file; SIGPIPE is ignored in the child when asked.
  pid_t start(const std::vector<std::string>& args, int out_fd = -1, bool ignore_sigpipe = false) {
    const fs::path out_file = dir_ / "captured" / "out";
    const fs::path err_file = dir_ / "captured" / "err";
    std::vector<std::string> all = {QMPC_CLI_PATH};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    if (pid == 0) {
      // only async-signal-safe calls between fork and exec
      ::signal(SIGPIPE, ignore_sigpipe ? SIG_IGN : SIG_DFL);
      int out = out_fd;
      if (out < 0) out = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (out < 0 || err < 0 || ::dup2(out, STDOUT_FILENO) < 0 || ::dup2(err, STDERR_FILENO) < 0)
        ::_exit(120);
      ::execv(argv[0], argv.data());
      ::_exit(121);
    }
    return pid;
  }

  ended wait_for(pid_t pid) const {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    ended e;
    if (WIFEXITED(status)) e.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) e.signal = WTERMSIG(status);
    e.err = read(dir_ / "captured" / "err");
    return e;
  }

  ended run(const std::vector<std::string>& args, int out_fd = -1, bool ignore_sigpipe = false) {
    return wait_for(start(args, out_fd, ignore_sigpipe));
  }
  std::string captured_out() const { return read(dir_ / "captured" / "out"); }

  /// The names in the work directory: what the outputs left there.
  std::set<std::string> left_in_work() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(work())) names.insert(e.path().filename());
    return names;
  }

  /// A device node that behaves as /dev/full, or nullopt with the reason it cannot be made.
  std::optional<fs::path> make_full_device(std::string& why) const {
    const fs::path node = work("full");
    if (::mknod(node.c_str(), S_IFCHR | 0666, ::makedev(1, 7)) != 0) {
      why = std::string("mknod: ") + std::strerror(errno);
      return std::nullopt;
    }
    const int fd = ::open(node.c_str(), O_WRONLY);
    if (fd < 0) { // a file system mounted nodev
      why = std::string("open of the node: ") + std::strerror(errno);
      fs::remove(node);
      return std::nullopt;
    }
    const ssize_t n = ::write(fd, "x", 1);
    const int write_errno = errno;
    ::close(fd);
    if (n >= 0 || write_errno != ENOSPC) {
      why = "the node does not refuse writes with ENOSPC";
      fs::remove(node);
      return std::nullopt;
    }
    return node;
  }

  fs::path dir_;
};

/// One line on stderr, "qmpc: ..." and a newline.
void expect_one_line(const std::string& err) {
  EXPECT_EQ(err.rfind("qmpc: ", 0), 0U) << err;
  ASSERT_FALSE(err.empty());
  EXPECT_EQ(err.find('\n'), err.size() - 1) << err;
}

bool is_char_device(const fs::path& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

TEST_F(Program, AFullDeviceAsOutputIsWrittenToAndStaysADevice) {
  std::string why;
  const auto full = make_full_device(why);
  if (!full) GTEST_SKIP() << "cannot make a full device here: " << why;
  const ended e = run({"solve", quad, "--json", "--output", full->string()});
  EXPECT_EQ(e.code, 2) << e;
  expect_one_line(e.err);
  EXPECT_NE(e.err.find(full->string()), std::string::npos) << e.err;
  EXPECT_NE(e.err.find("No space left on device"), std::string::npos) << e.err;
  EXPECT_TRUE(is_char_device(*full)) << "the device node was replaced";
  EXPECT_EQ(left_in_work(), std::set<std::string>{"full"});
  EXPECT_EQ(captured_out(), "");
}

TEST_F(Program, StandardOutputOnAFullDeviceIsExitStatus2) {
  std::string why;
  const auto full = make_full_device(why);
  if (!full) GTEST_SKIP() << "cannot make a full device here: " << why;
  const int fd = ::open(full->c_str(), O_WRONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"solve", quad, "--json"},
        std::vector<std::string>{"solve", quad, "--json", "--output", "-"},
        std::vector<std::string>{"check", quad, "--steps", "3", "--scalar", "f32"}}) {
    const ended e = run(args, fd);
    EXPECT_EQ(e.code, 2) << args[0] << ": " << e;
    expect_one_line(e.err);
    EXPECT_NE(e.err.find("(standard output)"), std::string::npos) << e.err;
    EXPECT_NE(e.err.find("No space left on device"), std::string::npos) << e.err;
  }
  ::close(fd);
  EXPECT_TRUE(is_char_device(*full));
}

// A closed pipe: with SIGPIPE at its default the program ends as coreutils do (the shell shows
// status 141); with SIGPIPE ignored the write fails with EPIPE, which is one line and status 2.
TEST_F(Program, AClosedPipeEndsTheProgramAsCoreutilsDo) {
  for (const bool ignored : {false, true}) {
    int fds[2];
    ASSERT_EQ(::pipe2(fds, O_CLOEXEC), 0);
    ::close(fds[0]); // nobody reads
    const ended e = run({"solve", quad, "--json"}, fds[1], ignored);
    ::close(fds[1]);
    if (!ignored) {
      EXPECT_EQ(e.signal, SIGPIPE) << e;
      EXPECT_EQ(e.err, "");
    } else {
      EXPECT_EQ(e.code, 2) << e;
      expect_one_line(e.err);
      EXPECT_NE(e.err.find("(standard output): the write failed (Broken pipe)"), std::string::npos)
          << e.err;
    }
  }
}

TEST_F(Program, ASymlinkIsFollowedAndStaysALink) {
  const ended plain = run({"solve", quad, "--json"});
  ASSERT_EQ(plain.code, 0) << plain;
  const std::string expected = captured_out();
  ASSERT_FALSE(expected.empty());
  fs::create_symlink("run-42.json", work("latest.json"));
  const ended e = run({"solve", quad, "--json", "--output", work("latest.json").string()});
  EXPECT_EQ(e.code, 0) << e;
  EXPECT_TRUE(fs::is_symlink(work("latest.json")));
  EXPECT_EQ(fs::read_symlink(work("latest.json")), "run-42.json");
  EXPECT_EQ(read(work("run-42.json")), expected);
  EXPECT_EQ(left_in_work(), (std::set<std::string>{"latest.json", "run-42.json"}));
}

TEST_F(Program, AFifoIsWrittenToWhileAnotherProcessReads) {
  const ended plain = run({"solve", quad, "--json"});
  ASSERT_EQ(plain.code, 0) << plain;
  const std::string expected = captured_out();
  const fs::path fifo = work("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  std::string got;
  std::thread reader([&] { got = read(fifo); });
  const ended e = run({"solve", quad, "--json", "--output", fifo.string()});
  reader.join();
  EXPECT_EQ(e.code, 0) << e;
  EXPECT_EQ(got, expected);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_EQ(left_in_work(), std::set<std::string>{"pipe"});
}

TEST_F(Program, ADirectoryAsOutputIsRefusedAndLeftAsItWas) {
  fs::create_directories(work("results"));
  std::ofstream(work("results") / "keep.txt") << "keep";
  const ended e = run({"solve", quad, "--json", "--output", work("results").string()});
  EXPECT_EQ(e.code, 2) << e;
  expect_one_line(e.err);
  EXPECT_NE(e.err.find(work("results").string() + ": (output): "), std::string::npos) << e.err;
  EXPECT_EQ(read(work("results") / "keep.txt"), "keep");
  EXPECT_EQ(left_in_work(), std::set<std::string>{"results"});
}

// SIGINT and SIGTERM at moments spread over a whole report (reading, the runs, rendering,
// writing): the program ends with 130 or 143 and nothing written, or it had finished; the
// directory then holds the earlier report whole or the new one complete, and nothing else is
// left beside it.
TEST_F(Program, AnInterruptAtAnyMomentLeavesTheEarlierReportOrTheNewOneWhole) {
  const std::vector<std::string> common = {"report",        quad,     "--steps",      "5",
                                           "--monte-carlo", "2",      "--scalar",     "f64",
                                           "--scalar",      "q15.16", "--sweep-word", "16"};
  const auto report = [&](const std::string& seed, const std::string& out) {
    std::vector<std::string> a = common;
    a.insert(a.end(), {"--seed", seed, "--out", work(out).string()});
    return a;
  };
  const auto snapshot = [](const fs::path& d) {
    std::vector<std::pair<std::string, std::string>> files;
    for (const auto& e : fs::directory_iterator(d))
      files.emplace_back(e.path().filename(), read(e.path()));
    std::sort(files.begin(), files.end());
    return files;
  };
  ASSERT_EQ(run(report("2", "new")).code, 0);
  const auto complete = snapshot(work("new"));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(report("1", "r")).code, 0);
  const auto whole = std::chrono::steady_clock::now() - t0;
  const auto earlier = snapshot(work("r"));
  ASSERT_NE(earlier, complete);

  int stopped = 0;
#ifdef QMPC_TEST_SANITIZED
  constexpr int moments = 6; // a run takes 2 s under the sanitizers: 10 moments took 26 s
#else
  constexpr int moments = 10;
#endif
  for (int k = 0; k <= moments; ++k) {
    const int sig = k % 2 == 0 ? SIGINT : SIGTERM;
    const pid_t pid = start(report("2", "r"));
    std::this_thread::sleep_for(whole * k / moments);
    ::kill(pid, sig);
    const ended e = wait_for(pid);
    SCOPED_TRACE("signal " + std::to_string(sig) + " after " + std::to_string(k) + "/" +
                 std::to_string(moments) + " of a run");
    const auto now = snapshot(work("r"));
    if (e.code == 0) {
      EXPECT_EQ(now, complete) << "finished, so the new report is complete";
      ASSERT_EQ(run(report("1", "r")).code, 0); // the earlier report again, for the next moment
    } else if (e.code) {
      EXPECT_EQ(*e.code, 128 + sig) << e;
      expect_one_line(e.err);
      EXPECT_NE(e.err.find("stopped by signal " + std::to_string(sig) + "; nothing was written"),
                std::string::npos)
          << e.err;
      EXPECT_EQ(now, earlier) << "stopped, so the earlier report is whole";
      ++stopped;
    } else {
      // before the program installed its handler: the default action, nothing written
      EXPECT_EQ(e.signal, sig) << e;
      EXPECT_EQ(now, earlier);
    }
    EXPECT_EQ(left_in_work(), (std::set<std::string>{"new", "r"}));
  }
  EXPECT_GE(stopped, moments / 2) << "most moments fall inside the run";
}

} // namespace
} // namespace qmpc::test
