#pragma once
// Stopping a long run cleanly: a signal handler (or anything else) asks, the engine stops at its
// next step by throwing `cancelled`, and whatever writes output never commits a partial result.

#include <atomic>
#include <stdexcept>
#include <string>

namespace qmpc::verify {

/// Thrown by the engine when a stop was asked for; `signal()` is what asked (0 when not a signal).
class cancelled : public std::runtime_error {
public:
  explicit cancelled(int signal)
      : std::runtime_error("stopped on request" + (signal != 0
                                                       ? " (signal " + std::to_string(signal) + ")"
                                                       : std::string())),
        signal_(signal) {}
  [[nodiscard]] int signal() const noexcept { return signal_; }

private:
  int signal_;
};

namespace detail {
inline std::atomic<int> cancel_request{-1}; // -1: none; lock-free, so a signal handler may set it
static_assert(std::atomic<int>::is_always_lock_free);
} // namespace detail

/// Asks every running check to stop at its next step. Async-signal-safe.
inline void request_cancel(int signal) noexcept { detail::cancel_request.store(signal); }
/// Withdraws the request (for tests that run several commands in one process).
inline void clear_cancel() noexcept { detail::cancel_request.store(-1); }
[[nodiscard]] inline bool cancel_requested() noexcept { return detail::cancel_request.load() >= 0; }
/// Throws `cancelled` when a stop was asked for.
inline void throw_if_cancelled() {
  const int s = detail::cancel_request.load();
  if (s >= 0) throw cancelled(s);
}

} // namespace qmpc::verify
