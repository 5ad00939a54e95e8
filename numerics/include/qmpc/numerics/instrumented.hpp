#pragma once
// instrumented<T>: a scalar that computes exactly as T and records, per named quantity, the
// range of the values it took (min, max, count) and the fixed-point events that happened while
// computing them. Quantity names come from the solver's structure: the core announces each
// named quantity it computes through scalar_traits<T>::observe(name, value), which is a no-op
// for every other type.
//
// Recording goes to the range_recorder installed on the current thread (range_recording);
// with none installed, instrumented<T> only computes.

#include <qmpc/numerics/scalar_traits.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace qmpc {

struct quantity_range {
  std::string name;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  std::uint64_t count = 0;
  std::uint64_t non_finite = 0;
  fixed_event_counts events; ///< events since the previous observation, attributed to this one
};

/// Collects quantity ranges; install it on a thread with range_recording.
class range_recorder {
public:
  void observe(const char* name, double value) {
    quantity_range& q = find(name);
    ++q.count;
    if (!std::isfinite(value)) {
      ++q.non_finite;
    } else {
      q.min = std::min(q.min, value);
      q.max = std::max(q.max, value);
    }
    const fixed_event_counts now = fixed_events();
    q.events.saturations += now.saturations - last_.saturations;
    q.events.wraps += now.wraps - last_.wraps;
    q.events.divisions_by_zero += now.divisions_by_zero - last_.divisions_by_zero;
    q.events.invalid += now.invalid - last_.invalid;
    q.events.checked_overflows += now.checked_overflows - last_.checked_overflows;
    last_ = now;
  }
  /// Starts attributing events from now (call before the computation to record).
  void sync_events() { last_ = fixed_events(); }
  [[nodiscard]] const std::vector<quantity_range>& ranges() const { return ranges_; }
  /// Adds another recorder's ranges into this one (for runs split over threads).
  void merge(const range_recorder& other) {
    for (const quantity_range& o : other.ranges_) {
      quantity_range& q = find(o.name.c_str());
      q.min = std::min(q.min, o.min);
      q.max = std::max(q.max, o.max);
      q.count += o.count;
      q.non_finite += o.non_finite;
      q.events.saturations += o.events.saturations;
      q.events.wraps += o.events.wraps;
      q.events.divisions_by_zero += o.events.divisions_by_zero;
      q.events.invalid += o.events.invalid;
      q.events.checked_overflows += o.events.checked_overflows;
    }
  }

private:
  quantity_range& find(const char* name) {
    for (quantity_range& q : ranges_)
      if (q.name == name) return q;
    ranges_.push_back({});
    ranges_.back().name = name;
    return ranges_.back();
  }
  std::vector<quantity_range> ranges_;
  fixed_event_counts last_;
};

namespace detail {
inline thread_local range_recorder* active_recorder = nullptr;
}

/// Installs a recorder on this thread for the lifetime of the object.
class range_recording {
public:
  explicit range_recording(range_recorder& r) : previous_(detail::active_recorder) {
    detail::active_recorder = &r;
    r.sync_events();
  }
  ~range_recording() { detail::active_recorder = previous_; }
  range_recording(const range_recording&) = delete;
  range_recording& operator=(const range_recording&) = delete;

private:
  range_recorder* previous_;
};

template <scalar T>
class instrumented {
public:
  constexpr instrumented() = default;
  explicit instrumented(const T& v) : v_(v) {}
  template <class A>
  requires std::constructible_from<T, A> &&(!std::same_as<std::remove_cvref_t<A>, T>)&&(
      !std::same_as<std::remove_cvref_t<A>, instrumented>)explicit instrumented(const A& a)
      : v_(static_cast<T>(a)) {}

  [[nodiscard]] const T& value() const { return v_; }
  explicit operator double() const { return scalar_traits<T>::to_double(v_); }

  friend instrumented operator+(const instrumented& a, const instrumented& b) {
    return instrumented(T(a.v_ + b.v_));
  }
  friend instrumented operator-(const instrumented& a, const instrumented& b) {
    return instrumented(T(a.v_ - b.v_));
  }
  friend instrumented operator*(const instrumented& a, const instrumented& b) {
    return instrumented(T(a.v_ * b.v_));
  }
  friend instrumented operator/(const instrumented& a, const instrumented& b) {
    return instrumented(T(a.v_ / b.v_));
  }
  instrumented operator-() const { return instrumented(T(-v_)); }
  instrumented operator+() const { return *this; }
  instrumented& operator+=(const instrumented& b) { return *this = *this + b; }
  instrumented& operator-=(const instrumented& b) { return *this = *this - b; }
  instrumented& operator*=(const instrumented& b) { return *this = *this * b; }
  instrumented& operator/=(const instrumented& b) { return *this = *this / b; }
  friend bool operator==(const instrumented& a, const instrumented& b) { return a.v_ == b.v_; }
  friend bool operator!=(const instrumented& a, const instrumented& b) { return !(a.v_ == b.v_); }
  friend bool operator<(const instrumented& a, const instrumented& b) { return a.v_ < b.v_; }
  friend bool operator>(const instrumented& a, const instrumented& b) { return b.v_ < a.v_; }
  friend bool operator<=(const instrumented& a, const instrumented& b) { return !(b.v_ < a.v_); }
  friend bool operator>=(const instrumented& a, const instrumented& b) { return !(a.v_ < b.v_); }

private:
  T v_{};
};

template <scalar T>
instrumented<T> abs(const instrumented<T>& x) {
  return x < instrumented<T>(T(0)) ? -x : x;
}
template <scalar T>
instrumented<T> sqrt(const instrumented<T>& x) {
  using std::sqrt;
  return instrumented<T>(T(sqrt(x.value())));
}
template <scalar T>
bool isfinite(const instrumented<T>& x) {
  return scalar_traits<T>::is_finite(x.value());
}
template <scalar T>
bool isnan(const instrumented<T>& x) {
  return std::isnan(scalar_traits<T>::to_double(x.value()));
}
template <scalar T>
bool isinf(const instrumented<T>& x) {
  return std::isinf(scalar_traits<T>::to_double(x.value()));
}

template <scalar T>
struct scalar_traits<instrumented<T>> {
  using I = instrumented<T>;
  using base = scalar_traits<T>;
  struct accumulator {
    typename base::accumulator acc = base::zero_accumulator();
  };
  static constexpr scalar_kind kind = base::kind;
  static constexpr int precision_bits = base::precision_bits;
  /// The same name as T: the arithmetic is T's.
  static std::string name() { return base::name(); }
  static I from_double(double x) { return I(base::from_double(x)); }
  static double to_double(const I& x) { return base::to_double(x.value()); }
  static I from_reference(const reference& x) { return I(base::from_reference(x)); }
  static reference to_reference(const I& x) { return base::to_reference(x.value()); }
  static double resolution() { return base::resolution(); }
  static double lowest() { return base::lowest(); }
  static double highest() { return base::highest(); }
  static double smallest_positive() { return base::smallest_positive(); }
  static double default_tolerance() { return base::default_tolerance(); }
  static accumulator zero_accumulator() { return {}; }
  static void mac(accumulator& a, const I& x, const I& y) {
    base::mac(a.acc, x.value(), y.value());
  }
  static I round(const accumulator& a) { return I(base::round(a.acc)); }
  static bool is_finite(const I& x) { return base::is_finite(x.value()); }
  static void observe(const char* quantity, const I& x) {
    if (detail::active_recorder != nullptr)
      detail::active_recorder->observe(quantity, base::to_double(x.value()));
  }
};

} // namespace qmpc

namespace Eigen {
template <class T>
struct NumTraits<qmpc::instrumented<T>> : GenericNumTraits<qmpc::instrumented<T>> {
  using I = qmpc::instrumented<T>;
  using Real = I;
  using NonInteger = I;
  using Literal = I;
  using Nested = I;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = NumTraits<T>::ReadCost,
    AddCost = NumTraits<T>::AddCost + 2,
    MulCost = NumTraits<T>::MulCost + 2
  };
  static I epsilon() { return I(NumTraits<T>::epsilon()); }
  static I dummy_precision() { return I(NumTraits<T>::dummy_precision()); }
  static I highest() { return I(NumTraits<T>::highest()); }
  static I lowest() { return I(NumTraits<T>::lowest()); }
  static int digits10() { return NumTraits<T>::digits10(); }
  static I infinity() { return I(NumTraits<T>::infinity()); }
  static I quiet_NaN() { return I(NumTraits<T>::quiet_NaN()); }
};
} // namespace Eigen
