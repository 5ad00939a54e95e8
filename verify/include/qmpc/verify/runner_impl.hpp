#pragma once
// The runner of one scalar type T: the controller step (controller_step.hpp, the code a target
// runs) with a recording trace policy, its inputs rounded into T and its outputs converted back
// exactly. Header-only so that tests can run the typed fixed<...> beside its run-time twin; the
// tool instantiates it for its few types in verify/src.

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/verify/fingerprint.hpp>
#include <qmpc/verify/runner.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <limits>

namespace qmpc::verify {

/// The trace policy of verification: per named quantity the range of its values and the
/// fixed-point events while computing it; per sweep the change of the multipliers and the
/// active set.
template <class T>
class recording_trace {
public:
  explicit recording_trace(const runner_options& o) : options_(o) {
    for (auto& e : table_) {
      e.min = std::numeric_limits<double>::infinity();
      e.max = -std::numeric_limits<double>::infinity();
    }
    sync_events();
  }

  void value(quantity q, const T& v) {
    if (!options_.record_ranges) return;
    quantity_range& e = table_[static_cast<std::size_t>(q)];
    if (e.count == 0 && e.non_finite == 0) order_.push_back(q);
    ++e.count;
    const double d = scalar_traits<T>::to_double(v);
    if (!std::isfinite(d)) {
      ++e.non_finite;
    } else {
      e.min = std::min(e.min, d);
      e.max = std::max(e.max, d);
    }
    if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) {
      const fixed_event_counts now = fixed_events();
      e.events += now - last_;
      last_ = now;
    }
  }

  /// The multipliers the sweeps start from (a Q format: to find the first sweep that leaves them
  /// all as they were).
  void sweeps_start(const T* lambda, int m) {
    first_repeat_ = 0;
    if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point)
      previous_.assign(lambda, lambda + m);
  }
  /// The first sweep of the last QP that left every lambda_i as it was (0: none did), where T is a
  /// Q format: a target's step (events not counted) computes no sweep after it.
  [[nodiscard]] int first_repeat() const { return first_repeat_; }

  void sweep_done(int sweep, const T* lambda, int m, const T& dlambda2) {
    if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) {
      if (first_repeat_ == 0) {
        bool same = previous_.size() == static_cast<std::size_t>(m);
        for (int i = 0; i < m && same; ++i)
          same = scalar_traits<T>::to_raw(previous_[static_cast<std::size_t>(i)]) ==
                 scalar_traits<T>::to_raw(lambda[i]);
        if (same) first_repeat_ = sweep;
        previous_.assign(lambda, lambda + m);
      }
    }
    if (!options_.record_sweeps || record_ == nullptr) return;
    fnv1a h;
    for (int i = 0; i < m; ++i)
      if (T(0) < lambda[i]) h.add(static_cast<std::uint64_t>(i + 1));
    record_->active_fingerprint.push_back(h.value());
    record_->dlambda2.push_back(scalar_traits<T>::to_double(dlambda2));
  }

  /// Attributes events from now on, and `carried` ones from before (earlier ones are not any
  /// quantity's).
  void sync_events(const fixed_event_counts& carried = {}) { last_ = fixed_events() - carried; }
  void record_into(step_record* r) { record_ = r; }

  [[nodiscard]] std::vector<quantity_range> ranges() const {
    std::vector<quantity_range> out;
    for (const quantity q : order_) {
      quantity_range e = table_[static_cast<std::size_t>(q)];
      e.name = to_string(q);
      out.push_back(std::move(e));
    }
    return out;
  }

private:
  runner_options options_;
  std::array<quantity_range, quantity_count> table_{};
  std::vector<quantity> order_;
  fixed_event_counts last_;
  step_record* record_ = nullptr;
  std::vector<T> previous_; ///< a Q format: lambda after the last sweep
  int first_repeat_ = 0;
};

/// No format to install: every type but the run-time Q format carries its format in the type.
struct no_context {};
inline int enter(const no_context&) { return 0; }
inline qformat_scope enter(const qformat_context& c) { return qformat_scope(c); }

template <scalar T, class Context = no_context>
class runner_impl final : public controller_runner {
public:
  runner_impl(const controller_offline& off, scalar_spec spec, const runner_options& options,
              Context context = {})
      : context_(std::move(context)), trace_(options), data_(make_data(off)),
        ws_(data_.solver.dims), x_(zeros(data_.solver.dims.nx())), xm_(zeros(data_.solver.dims.n)),
        xm_prev_(xm_), u_prev_(zeros(data_.solver.dims.p)), u_(u_prev_), du_(u_prev_),
        r_(zeros(data_.solver.dims.q)) {
    [[maybe_unused]] const auto scope = enter(context_);
    using tr = scalar_traits<T>;
    info_.name = std::string(tr::name());
    info_.spec = spec;
    info_.kind = tr::kind;
    info_.lowest = tr::lowest();
    info_.highest = tr::highest();
    info_.resolution = tr::resolution();
    info_.tolerance_in_type = tr::to_double(tr::from_double(off.settings.tolerance));
    info_.kkt_tolerance_in_type = tr::to_double(tr::from_double(off.settings.kkt_tolerance));
  }

  [[nodiscard]] const representation_info& info() const override { return info_; }

  void start(const vector<R>& xm_prev, const vector<R>& u_prev, const vector<R>& r) override {
    [[maybe_unused]] const auto scope = enter(context_);
    // events before the loop (the runner's making, another runner's on this thread) are no
    // quantity's
    trace_.sync_events();
    // the loop's starting values rounded into the type: their events are the first step's
    const fixed_event_scope events;
    round_into(xm_prev, xm_prev_);
    round_into(u_prev, u_prev_);
    round_into(r, r_);
    start_events_ = events.counts();
  }

  void step(const vector<R>& xm, step_record& out) override {
    [[maybe_unused]] const auto scope = enter(context_);
    // another runner's events on this thread since this one's last call are no quantity's; the
    // loop's starting values' are the first step's
    trace_.sync_events(start_events_);
    // the step's events include the rounding of its measured state into the type (a value beyond
    // the format saturates there, as a target's conversion of its measurement would), as solve()
    // counts the rounding of its inputs
    const fixed_event_scope events;
    round_into(xm, xm_);
    begin(out);
    out.u_prev = exact(u_prev_);
    const controller_buffers<T> b{ws_.buffers(),  x_.data(), xm_prev_.data(),
                                  u_prev_.data(), u_.data(), du_.data()};
    const controller_outcome<T> o = controller_step(data_.view(), b, xm_.data(), r_.data(), trace_);
    out.events = events.counts();
    out.events += start_events_;
    start_events_ = {};
    trace_.record_into(nullptr);
    out.status = o.status;
    out.polished = o.polished;
    out.sweeps = o.sweeps;
    out.computed_sweeps = computed_sweeps(o.sweeps);
    out.last_dlambda2 = scalar_traits<T>::to_double(o.last_dlambda2);
    out.projection_distance = scalar_traits<T>::to_double(o.projection_distance);
    out.dU = exact(ws_.dU);
    out.lambda = exact(ws_.lambda);
    out.u = exact(u_);
    out.du = exact(du_);
  }

  void solve(const vector<R>& x, const vector<R>& r, const vector<R>& u_prev,
             step_record& out) override {
    [[maybe_unused]] const auto scope = enter(context_);
    trace_.sync_events();
    const fixed_event_scope events;
    vector<T> xt, rt, ut;
    round_into(x, xt);
    round_into(r, rt);
    round_into(u_prev, ut);
    begin(out);
    out.u_prev = exact(ut);
    const hildreth_outcome<T> o = hildreth_step(data_.solver.view(), ws_.buffers(), xt.data(),
                                                rt.data(), ut.data(), false, trace_);
    out.events = events.counts();
    trace_.record_into(nullptr);
    out.status = o.status;
    out.polished = o.polished;
    out.sweeps = o.sweeps;
    out.computed_sweeps = computed_sweeps(o.sweeps);
    out.last_dlambda2 = scalar_traits<T>::to_double(o.last_dlambda2);
    out.dU = exact(ws_.dU);
    out.lambda = exact(ws_.lambda);
  }

  [[nodiscard]] std::vector<quantity_range> ranges() const override { return trace_.ranges(); }

  [[nodiscard]] controller_image image() const override {
    const step_dims& d = data_.solver.dims;
    const auto array = [](const char* name, int rows, int cols, const std::vector<T>& v) {
      return raw_array{name, rows, cols, raw_bits(v.data(), v.size())};
    };
    const hildreth_data<T>& s = data_.solver;
    controller_image im;
    im.dims = d;
    im.data = {array("Kx", d.nu, d.nx(), s.Kx),
               array("Kr", d.nu, d.q, s.Kr),
               array("M", d.m, d.nu, s.M),
               array("g0", d.m, 1, s.g0),
               array("Gu", d.m, d.p, s.Gu),
               array("Gx", d.m, d.nx(), s.Gx),
               array("Tdual", d.m, d.m, s.Tdual),
               array("neg_diag", d.m, 1, s.neg_diag),
               array("inv_diag", d.m, 1, s.inv_diag),
               array("EinvMt", d.nu, d.m, s.EinvMt),
               array("Cm", d.q, d.n, data_.Cm),
               array("du_lo", d.p, 1, data_.du_lo),
               array("du_hi", d.p, 1, data_.du_hi),
               array("u_lo", d.p, 1, data_.u_lo),
               array("u_hi", d.p, 1, data_.u_hi)};
    im.tolerance = raw_bits(&s.tolerance, 1).front();
    im.max_sweeps = s.max_sweeps;
    im.update = s.update;
    im.relaxed = s.relaxed;
    im.omega = raw_bits(&s.omega, 1).front();
    im.stop = s.stop;
    im.kkt_tolerance = raw_bits(&s.kkt_tolerance, 1).front();
    im.lambda_guard = raw_bits(&s.lambda_guard, 1).front();
    im.warm_start = data_.options.warm_start;
    im.project_applied_move = data_.options.project_applied_move;
    im.shift_from = data_.shift_from;
    im.partner = s.partner;
    im.pair_rows = s.pair_rows;
    im.pair_of = s.pair_of;
    if (!s.partner.empty()) {
      const auto pairs = static_cast<int>(s.pair_rows.size());
      im.data.push_back(array("pair_T", pairs, pairs, s.pair_T));
    }
    im.polish_rounds = s.polish_rounds;
    im.polish_pivot = raw_bits(&s.polish_pivot, 1).front();
    im.xm_prev = raw_bits(xm_prev_);
    im.u_prev = raw_bits(u_prev_);
    im.lambda = raw_bits(ws_.lambda);
    im.r = raw_bits(r_);
    im.xm = raw_bits(xm_);
    im.dU = raw_bits(ws_.dU);
    return im;
  }

private:
  static vector<T> zeros(int n) { return vector<T>::Constant(n, T{}); }

  /// A value's storage as an integer: a Q format's raw integer, a float's bits (zero-extended).
  static std::vector<std::int64_t> raw_bits(const T* v, std::size_t n) {
    std::vector<std::int64_t> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) {
        out[i] = scalar_traits<T>::to_raw(v[i]);
      } else if constexpr (sizeof(T) == 8) {
        out[i] = std::bit_cast<std::int64_t>(v[i]);
      } else if constexpr (sizeof(T) == 4) {
        out[i] = std::bit_cast<std::uint32_t>(v[i]);
      } else if constexpr (sizeof(T) == 2) {
        out[i] = std::bit_cast<std::uint16_t>(v[i]);
      } else {
        out[i] = 0; // the 50-digit reference has no fixed-width storage
      }
    }
    return out;
  }
  static std::vector<std::int64_t> raw_bits(const vector<T>& v) {
    return raw_bits(v.data(), static_cast<std::size_t>(v.size()));
  }

  controller_data<T> make_data(const controller_offline& off) {
    [[maybe_unused]] const auto scope = enter(context_);
    return make_controller_data<T>(off);
  }
  static void round_into(const vector<R>& from, vector<T>& to) {
    to = vector<T>::Constant(from.size(), T{});
    for (Eigen::Index i = 0; i < from.size(); ++i) to(i) = from_reference<T>(from(i));
  }
  static vector<R> exact(const vector<T>& v) {
    vector<R> out(v.size());
    for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = to_reference(v(i));
    return out;
  }
  /// The sweeps the step without a trace computes (step_record::computed_sweeps).
  [[nodiscard]] int computed_sweeps(int sweeps) const {
    const int first = trace_.first_repeat();
    if (accumulator_wraps<T>()) return sweeps; // a wrapping sum of squares: no shortcut
    return first > 0 && first < sweeps ? first : sweeps;
  }
  void begin(step_record& out) {
    out.dlambda2.clear();
    out.active_fingerprint.clear();
    trace_.record_into(&out);
  }

  Context context_;
  representation_info info_;
  recording_trace<T> trace_;
  fixed_event_counts start_events_; ///< start()'s, until the first step counts them
  controller_data<T> data_;
  hildreth_workspace<T> ws_;
  vector<T> x_, xm_, xm_prev_, u_prev_, u_, du_, r_;
};

} // namespace qmpc::verify
