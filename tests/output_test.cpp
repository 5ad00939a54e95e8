// The output module: what a write does to each kind of thing a path can name, and that no
// failure or interruption ever leaves a partial file, a temporary, or a replaced device behind.
// Cases that need a privilege this machine lacks (a device node, a mount) say so and fall back
// to the module's fault seam, which makes a named stage fail with a chosen errno.

#include "output.hpp"
#include "qmpc_test_paths.hpp"
#include "support/read.hpp"
#include "support/test_dir.hpp"

#include <qmpc/verify/cancel.hpp>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace qmpc::test {
namespace {

namespace fs = std::filesystem;
using cli::output_error;
using cli::output_stage;

constexpr output_stage every_stage[] = {output_stage::create, output_stage::write,
                                        output_stage::flush, output_stage::commit,
                                        output_stage::sync_directory};

class Output : public ::testing::Test {
protected:
  void SetUp() override { dir_ = fresh_test_dir("output"); }
  void TearDown() override {
    cli::output_fault = nullptr;
    verify::clear_cancel();
    if (mounted_) ::umount2(mount_point_.c_str(), MNT_DETACH);
    std::error_code ignore;
    fs::permissions(dir_, fs::perms::all, ignore);
    fs::remove_all(dir_, ignore);
  }
  fs::path path(const std::string& name) const { return dir_ / name; }
  /// No temporary file or directory of the module is left in `where`.
  void expect_no_temporaries(const fs::path& where) const {
    for (const auto& e : fs::directory_iterator(where))
      EXPECT_EQ(e.path().filename().string().rfind(".qmpc-", 0), std::string::npos)
          << "left behind: " << e.path();
  }
  /// A small tmpfs of `size` at `where` (read-only when asked), when this process may mount.
  bool mount_tmpfs(const fs::path& where, const char* size, bool read_only) {
    fs::create_directories(where);
    const std::string options = std::string("size=") + size;
    if (::mount("tmpfs", where.c_str(), "tmpfs", read_only ? MS_RDONLY : 0, options.c_str()) != 0)
      return false;
    mounted_ = true;
    mount_point_ = where;
    return true;
  }
  void write(const fs::path& p, const std::string& text) {
    std::ostringstream unused;
    cli::write_output(p.string(), text, unused);
  }

  fs::path dir_;
  fs::path mount_point_;
  bool mounted_ = false;
};

TEST_F(Output, ReplacesARegularFileWholeAndKeepsItsMode) {
  const fs::path f = path("out.json");
  std::ofstream(f) << "old";
  ::chmod(f.c_str(), 0640);
  write(f, "new text\n");
  EXPECT_EQ(read(f), "new text\n");
  struct stat st {};
  ASSERT_EQ(::stat(f.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640U);
  write(path("fresh.json"), "made");
  EXPECT_EQ(read(path("fresh.json")), "made");
  expect_no_temporaries(dir_);
}

TEST_F(Output, FollowsASymlinkAndReplacesItsTarget) {
  std::ofstream(path("run-42.json")) << "old";
  fs::create_symlink("run-42.json", path("latest.json"));
  write(path("latest.json"), "run 43");
  EXPECT_TRUE(fs::is_symlink(path("latest.json")));
  EXPECT_EQ(read(path("run-42.json")), "run 43");
  // a dangling link names the file to create
  fs::create_symlink("not-yet.json", path("next.json"));
  write(path("next.json"), "created");
  EXPECT_TRUE(fs::is_symlink(path("next.json")));
  EXPECT_EQ(read(path("not-yet.json")), "created");
  expect_no_temporaries(dir_);
}

// A full device (major 1, minor 7, what /dev/full is) made here: the write fails, says why, and
// the node stays a device.
TEST_F(Output, AFullDeviceIsWrittenToNotReplaced) {
  const fs::path dev = path("full");
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0)
    GTEST_SKIP() << "mknod needs CAP_MKNOD: " << std::strerror(errno);
  try {
    write(dev, "text");
    ADD_FAILURE() << "a write to a full device succeeded";
  } catch (const output_error& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  struct stat st {};
  ASSERT_EQ(::lstat(dev.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  expect_no_temporaries(dir_);
}

TEST_F(Output, AFifoIsWrittenToWhileAnotherProcessReads) {
  const fs::path fifo = path("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = read(fifo); });
  write(fifo, "through the pipe");
  reader.join();
  EXPECT_EQ(received, "through the pipe");
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST_F(Output, ADirectoryOrASocketIsRefusedAndLeftAsItWas) {
  fs::create_directories(path("a_dir"));
  EXPECT_THROW(write(path("a_dir"), "x"), output_error);
  EXPECT_TRUE(fs::is_directory(path("a_dir")));
  EXPECT_TRUE(fs::is_empty(path("a_dir")));
  const fs::path sock = path("sock");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string name = sock.string();
  ASSERT_LT(name.size(), sizeof addr.sun_path);
  std::copy(name.begin(), name.end(), addr.sun_path);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  try {
    write(sock, "x");
    ADD_FAILURE() << "a socket was written";
  } catch (const output_error& e) {
    EXPECT_NE(std::string(e.what()).find("found a socket"), std::string::npos) << e.what();
  }
  ::close(fd);
  struct stat st {};
  ASSERT_EQ(::lstat(sock.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
}

// A read-only directory: a read-only tmpfs where this process may mount (root ignores the mode
// bits of a directory), the directory's mode otherwise.
TEST_F(Output, AReadOnlyDirectoryIsRefusedAndNothingChanges) {
  const fs::path ro = path("ro");
  if (!mount_tmpfs(ro, "64k", true)) {
    if (::geteuid() == 0) GTEST_SKIP() << "root without mount: the mode bits would not stop it";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  }
  try {
    write(ro / "out.json", "x");
    ADD_FAILURE() << "a read-only directory was written";
  } catch (const output_error& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.find("Read-only file system") != std::string::npos ||
                m.find("Permission denied") != std::string::npos)
        << m;
  }
  EXPECT_TRUE(fs::is_empty(ro));
}

// A full file system: a 16 KiB tmpfs where this process may mount, the fault seam (ENOSPC on the
// write) otherwise. The earlier file stays as it was.
TEST_F(Output, AFullFileSystemLeavesTheEarlierFileWhole) {
  const fs::path small = path("small");
  fs::path target = small / "out.json";
  const std::string big(200000, 'x');
  if (!mount_tmpfs(small, "16k", false)) {
    fs::create_directories(small);
    cli::output_fault = [](output_stage s) { return s == output_stage::write ? ENOSPC : 0; };
  }
  std::ofstream(target) << "earlier";
  try {
    write(target, big);
    ADD_FAILURE() << "200 kB fit a 16 KiB file system";
  } catch (const output_error& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read(target), "earlier");
  expect_no_temporaries(small);
}

// A failure at every stage of an atomic write: before the rename the earlier file is whole;
// after it (the flush of the directory) the new one is.
TEST_F(Output, AFailureAtEveryStageLeavesOneWholeFile) {
  for (const output_stage stage : every_stage) {
    const fs::path f = path("out.json");
    std::ofstream(f, std::ios::trunc) << "earlier";
    cli::output_fault = [stage](output_stage s) { return s == stage ? EIO : 0; };
    EXPECT_THROW(write(f, "new"), output_error) << static_cast<int>(stage);
    const std::string now = read(f);
    EXPECT_EQ(now, stage == output_stage::sync_directory ? "new" : "earlier")
        << static_cast<int>(stage);
    expect_no_temporaries(dir_);
  }
}

TEST_F(Output, ADirectoryIsReplacedWholeOrNotAtAll) {
  const fs::path d = path("report");
  cli::write_directory(d.string(), {{"report.json", "1"}, {"index.html", "a"}});
  EXPECT_EQ(read(d / "report.json"), "1");
  // an earlier report is replaced whole, in one step
  cli::write_directory(d.string(), {{"report.json", "2"}});
  EXPECT_EQ(read(d / "report.json"), "2");
  EXPECT_FALSE(fs::exists(d / "index.html"));
  // through a symlink, the directory it names
  fs::create_symlink("report", path("latest"));
  cli::write_directory(path("latest").string(), {{"report.json", "3"}});
  EXPECT_TRUE(fs::is_symlink(path("latest")));
  EXPECT_EQ(read(d / "report.json"), "3");
  // a failure at any stage before the exchange leaves the earlier report
  for (const output_stage stage :
       {output_stage::create, output_stage::write, output_stage::flush, output_stage::commit}) {
    cli::output_fault = [stage](output_stage s) { return s == stage ? EIO : 0; };
    EXPECT_THROW(cli::write_directory(d.string(), {{"report.json", "4"}}), output_error);
    EXPECT_EQ(read(d / "report.json"), "3") << static_cast<int>(stage);
    expect_no_temporaries(dir_);
  }
  cli::output_fault = nullptr;
  // a directory that is not a report is left alone
  fs::create_directories(path("mine"));
  std::ofstream(path("mine") / "notes.txt") << "keep";
  EXPECT_THROW(cli::write_directory(path("mine").string(), {{"report.json", "x"}}), output_error);
  EXPECT_EQ(read(path("mine") / "notes.txt"), "keep");
  expect_no_temporaries(dir_);
}

// A stop asked for while the output is being written: before the rename, nothing is written;
// after it, the new output is whole.
TEST_F(Output, AStopAtEveryStageLeavesOneWholeOutput) {
  for (const output_stage stage : every_stage) {
    const fs::path f = path("out.json");
    std::ofstream(f, std::ios::trunc) << "earlier";
    verify::clear_cancel();
    cli::output_fault = [stage](output_stage s) {
      if (s == stage) verify::request_cancel(SIGINT);
      return 0;
    };
    const bool before_commit = stage != output_stage::sync_directory;
    if (before_commit) {
      EXPECT_THROW(write(f, "new"), verify::cancelled) << static_cast<int>(stage);
    } else {
      write(f, "new");
    }
    EXPECT_EQ(read(f), before_commit ? "earlier" : "new") << static_cast<int>(stage);
    expect_no_temporaries(dir_);
  }
}

// The stream buffer of the program's standard output notices a failed write.
TEST_F(Output, AFailedWriteToAStreamIsNoticed) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ::close(fds[0]); // nobody reads: EPIPE (SIGPIPE is ignored here)
  struct sigaction ignore {
  }, old{};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ignore, &old);
  {
    cli::fd_streambuf buf(fds[1]);
    std::ostream os(&buf);
    os << std::string(100000, 'x');
    os.flush();
    EXPECT_EQ(buf.error(), EPIPE);
    EXPECT_FALSE(os.good());
  }
  sigaction(SIGPIPE, &old, nullptr);
  ::close(fds[1]);
}

} // namespace
} // namespace qmpc::test
