#pragma once
// `qmpc certify SCENARIO --scalar NAME [--out FILE]`: the range certificate of the controller
// step over the scenario's envelope; `qmpc certify --check FILE`: the independent checker.

#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>

namespace qmpc::cli {

struct certify_request {
  std::string scenario;
  std::string scalar = "q15.16";
  std::string out;   ///< the certificate file (none when empty)
  std::string check; ///< check this certificate instead
  int word = 0;      ///< also search the splits of this word (16, 32); 0: the scalar's own
  bool no_word = false;
  int samples = 256;
  bool no_corners = false;
  std::uint64_t seed = 1;
  bool json = false;   ///< print the certificate instead of the summary
  double max_work = 0; ///< refuse a run whose bound exceeds this (0: no cap)
};

class certify_input_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// 0: certified (or the certificate checks), 1: not proven overflow-free (or the certificate
/// fails its check); throws on bad input (the caller prints the one line and exits with 2).
int run_certify(const certify_request& r, std::ostream& out);

} // namespace qmpc::cli
