#pragma once
// Host side: per-thread counters of every fixed-point event (saturation, wrap, division by
// zero, invalid operation) so that verification can report them instead of hiding them.
// `counted_events` is the event policy of fixed<I, F, R, O, counted_events>; the run-time twin
// (qvalue.hpp) counts into the same counters.

#include <qmpc/numerics/fixed.hpp>

#include <cstdint>
#include <string>

namespace qmpc {

/// The first overflow seen by a `checked` fixed-point operation, with its operands.
struct overflow_record {
  bool present = false;
  std::string format;    ///< e.g. "q3.4:checked"
  std::string operation; ///< "+", "-", "*", "/", "neg", "from_double", "from_int", "convert", ...
  double lhs = 0.0;      ///< operands as doubles (rounded to nearest for 64-bit formats)
  double rhs = 0.0;
  std::int64_t lhs_raw = 0; ///< operands as raw integers (0 where an operand is not fixed)
  std::int64_t rhs_raw = 0;
  double exact_result = 0.0; ///< the mathematically exact result that did not fit
};

struct fixed_event_counts {
  std::uint64_t saturations = 0;       ///< results clamped to the format's range
  std::uint64_t wraps = 0;             ///< results reduced modulo 2^(1+I+F)
  std::uint64_t divisions_by_zero = 0; ///< x / 0 (the result saturates)
  std::uint64_t invalid = 0;           ///< NaN converted to fixed, sqrt of a negative number
  std::uint64_t checked_overflows = 0; ///< overflows under the `checked` policy (also saturated)

  [[nodiscard]] std::uint64_t total() const noexcept {
    return saturations + wraps + divisions_by_zero + invalid + checked_overflows;
  }
  fixed_event_counts& operator+=(const fixed_event_counts& o) noexcept {
    saturations += o.saturations;
    wraps += o.wraps;
    divisions_by_zero += o.divisions_by_zero;
    invalid += o.invalid;
    checked_overflows += o.checked_overflows;
    return *this;
  }
  fixed_event_counts& operator-=(const fixed_event_counts& o) noexcept {
    saturations -= o.saturations;
    wraps -= o.wraps;
    divisions_by_zero -= o.divisions_by_zero;
    invalid -= o.invalid;
    checked_overflows -= o.checked_overflows;
    return *this;
  }
  friend fixed_event_counts operator-(fixed_event_counts a, const fixed_event_counts& b) noexcept {
    return a -= b;
  }
  friend bool operator==(const fixed_event_counts&, const fixed_event_counts&) = default;
};

namespace detail {
struct fixed_event_state {
  fixed_event_counts counts;
  overflow_record first_overflow;
};
inline thread_local fixed_event_state tls_fixed_events;
} // namespace detail

/// The event policy that counts, per thread (host analysis and tests).
struct counted_events {
  static constexpr bool records = true;
  static void saturation() noexcept { ++detail::tls_fixed_events.counts.saturations; }
  static void wrap() noexcept { ++detail::tls_fixed_events.counts.wraps; }
  static void division_by_zero() noexcept { ++detail::tls_fixed_events.counts.divisions_by_zero; }
  static void invalid() noexcept { ++detail::tls_fixed_events.counts.invalid; }
  static void checked_overflow(const overflow_event& e) {
    auto& ev = detail::tls_fixed_events;
    ++ev.counts.checked_overflows;
    if (!ev.first_overflow.present)
      ev.first_overflow = {true,  e.format,  e.operation, e.lhs,
                           e.rhs, e.lhs_raw, e.rhs_raw,   e.exact_result};
  }
};

/// fixed<I, F, R, O> with its events counted.
template <int I, int F, class R = round_nearest, class O = saturate>
using counted_fixed = fixed<I, F, R, O, counted_events>;

/// Counts of this thread's fixed-point events since the last reset.
[[nodiscard]] inline fixed_event_counts fixed_events() noexcept {
  return detail::tls_fixed_events.counts;
}

/// The first overflow this thread saw under the `checked` policy since the last reset.
[[nodiscard]] inline const overflow_record& first_checked_overflow() noexcept {
  return detail::tls_fixed_events.first_overflow;
}

/// Resets this thread's counters and the first-overflow record.
inline void reset_fixed_events() noexcept { detail::tls_fixed_events = {}; }

/// Counts the events that happen while it lives (on this thread), without disturbing the totals.
class fixed_event_scope {
public:
  fixed_event_scope() noexcept : start_(fixed_events()) {}
  [[nodiscard]] fixed_event_counts counts() const noexcept { return fixed_events() - start_; }

private:
  fixed_event_counts start_;
};

} // namespace qmpc
