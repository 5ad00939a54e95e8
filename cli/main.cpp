// qmpc: will this MPC still be right in float or fixed point, and what does each choice cost?
//
// Standard output and error go through fd_streambuf, so that a failed write (a full disk, a
// closed pipe with SIGPIPE ignored) is one line on stderr and exit status 2, never a silent
// success. A closed pipe with SIGPIPE at its default ends the program as it ends coreutils
// (status 141). SIGINT and SIGTERM stop a run at its next step, with nothing written (status 130
// and 143); a second one ends it at once.

#include "app.hpp"
#include "output.hpp"

#include <qmpc/verify/cancel.hpp>

#include <csignal>
#include <cstring>
#include <ostream>

#include <unistd.h>

namespace {
extern "C" void on_stop_signal(int signal) { qmpc::verify::request_cancel(signal); }

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = static_cast<int>(SA_RESETHAND); // the second signal takes its default action
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
} // namespace

int main(int argc, char** argv) {
  install_stop_handlers();
  qmpc::cli::fd_streambuf out_buf(STDOUT_FILENO);
  qmpc::cli::fd_streambuf err_buf(STDERR_FILENO);
  std::ostream out(&out_buf);
  std::ostream err(&err_buf);
  int rc = qmpc::cli::run_app(argc, argv, out, err, isatty(STDERR_FILENO) == 1);
  out.flush();
  // a failed write the program has not reported yet (it reports those of its outputs itself)
  if (out_buf.error() != 0 && rc == qmpc::cli::exit_ok) {
    err << "qmpc: (standard output): the write failed (" << std::strerror(out_buf.error()) << ")\n";
    rc = qmpc::cli::exit_bad_input;
  }
  err.flush();
  if (err_buf.error() != 0 && rc == qmpc::cli::exit_ok) rc = qmpc::cli::exit_bad_input;
  return rc;
}
