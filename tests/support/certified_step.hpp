#pragma once
// One controller step in a Q format, run at given inputs with a trace that records every value
// by quantity and entry, each checked against the certificate's bound of that entry (the
// soundness test and the certificate fuzz harness share it).

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/proofs/certificate.hpp>
#include <qmpc/proofs/certify.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace qmpc::test {

using proofs::interval;
using proofs::rational;

inline qformat format_named(const std::string& name) { return parse_scalar_name(name).format; }

// Records every value of one step by quantity and entry, as certify's own run does not: this
// test's check is independent of it.
class entry_trace {
public:
  explicit entry_trace(const step_dims& d) {
    size_ = {d.nx(), d.nu, d.m, d.m, d.m, d.m, d.m, 1, d.nu, d.nu, d.p};
  }
  void start() { count_.fill(0); }
  void value(quantity q, const qvalue& v) {
    const auto k = static_cast<std::size_t>(q);
    seen.push_back({q, count_[k]++ % size_[k], v.raw()});
  }
  void sweep_done(int, const qvalue*, int, const qvalue&) {}
  struct entry {
    quantity q;
    int index;
    std::int64_t raw;
  };
  std::vector<entry> seen;

private:
  std::array<int, quantity_count> size_{};
  std::array<int, quantity_count> count_{};
};

// The bounds of one certificate, by (quantity name, entry).
struct bound_table {
  std::map<std::pair<std::string, int>, interval> by_entry;
  explicit bound_table(const proofs::derivation& r) {
    for (const proofs::quantity_bound& b : r.bounds) by_entry[{b.quantity, b.index}] = b.value;
  }
};

/// Runs the controller step in the format at one input and checks every traced value against its
/// bound; returns the first value outside, or "".
class certified_step {
public:
  certified_step(const scenario& sc, const qformat& f)
      : ctx_(f), off_(prepare_controller(sc.problem)), cd_(in_format(ctx_, off_)),
        data_(proofs::collect(sc, f)), bounds_(proofs::derive(data_, *proofs::propose_dual(data_))),
        table_(bounds_) {}

  [[nodiscard]] const proofs::step_data& data() const { return data_; }
  [[nodiscard]] const proofs::derivation& bounds() const { return bounds_; }

  // inputs as raw integers of the format: xm, xm - xm_prev, r, u(k-1)
  std::string run(const std::vector<std::int64_t>& xm, const std::vector<std::int64_t>& dx,
                  const std::vector<std::int64_t>& r, const std::vector<std::int64_t>& u_prev) {
    const qformat_scope scope(ctx_);
    const step_dims& d = cd_.solver.dims;
    hildreth_workspace<qvalue> ws(d);
    std::vector<qvalue> x(static_cast<std::size_t>(d.nx())), xm_prev, up,
        u(static_cast<std::size_t>(d.p)), du(static_cast<std::size_t>(d.p)), xmv, rv;
    for (std::size_t i = 0; i < xm.size(); ++i) {
      xmv.push_back(qvalue::from_raw(xm[i]));
      xm_prev.push_back(qvalue::from_raw(xm[i]) - qvalue::from_raw(dx[i]));
    }
    for (const auto v : r) rv.push_back(qvalue::from_raw(v));
    for (const auto v : u_prev) up.push_back(qvalue::from_raw(v));
    const controller_buffers<qvalue> b{ws.buffers(), x.data(), xm_prev.data(),
                                       up.data(),    u.data(), du.data()};
    entry_trace trace(d);
    trace.start();
    (void)controller_step(cd_.view(), b, xmv.data(), rv.data(), trace);
    const rational lsb = data_.format.lsb();
    for (const auto& e : trace.seen) {
      const auto it = table_.by_entry.find({to_string(e.q), e.index});
      if (it == table_.by_entry.end()) return std::string(to_string(e.q)) + ": no bound";
      const rational v = rational(proofs::integer(e.raw)) * lsb;
      if (v < it->second.lo || it->second.hi < v)
        return std::string(to_string(e.q)) + "[" + std::to_string(e.index + 1) +
               "] = " + std::to_string(proofs::to_double(v)) + " outside [" +
               std::to_string(proofs::to_double(it->second.lo)) + ", " +
               std::to_string(proofs::to_double(it->second.hi)) + "]";
    }
    ++steps;
    return "";
  }

  // the envelope's raw boxes
  [[nodiscard]] std::vector<std::pair<std::int64_t, std::int64_t>> boxes() const {
    std::vector<std::pair<std::int64_t, std::int64_t>> out;
    const rational s = proofs::pow2(data_.format.fraction_bits);
    for (const auto* b : {&data_.xm, &data_.dx, &data_.r, &data_.u_prev})
      for (const interval& i : *b)
        out.push_back({proofs::floor_of(i.lo * s).convert_to<std::int64_t>(),
                       proofs::floor_of(i.hi * s).convert_to<std::int64_t>()});
    return out;
  }

  std::string run_flat(const std::vector<std::int64_t>& v) {
    const std::size_t n = data_.xm.size(), q = data_.r.size(), p = data_.u_prev.size();
    const auto part = [&](std::size_t at, std::size_t len) {
      return std::vector<std::int64_t>(v.begin() + static_cast<std::ptrdiff_t>(at),
                                       v.begin() + static_cast<std::ptrdiff_t>(at + len));
    };
    return run(part(0, n), part(n, n), part(2 * n, q), part(2 * n + q, p));
  }

  int steps = 0;

private:
  static controller_data<qvalue> in_format(const qformat_context& ctx,
                                           const controller_offline& off) {
    const qformat_scope scope(ctx);
    return make_controller_data<qvalue>(off);
  }
  qformat_context ctx_;
  controller_offline off_;
  controller_data<qvalue> cd_;
  proofs::step_data data_;
  proofs::derivation bounds_;
  bound_table table_;
};

// Records every value of one floating-point step by quantity and entry, exactly.
class float_entry_trace {
public:
  explicit float_entry_trace(const step_dims& d) {
    size_ = {d.nx(), d.nu, d.m, d.m, d.m, d.m, d.m, 1, d.nu, d.nu, d.p};
  }
  void start() { count_.fill(0); }
  template <class T>
  void value(quantity q, const T& v) {
    const auto k = static_cast<std::size_t>(q);
    seen.push_back({q, count_[k]++ % size_[k], static_cast<double>(v)});
  }
  template <class T>
  void sweep_done(int, const T*, int, const T&) {}
  struct entry {
    quantity q;
    int index;
    double value;
  };
  std::vector<entry> seen;

private:
  std::array<int, quantity_count> size_{};
  std::array<int, quantity_count> count_{};
};

/// The same for f32 or f64 (T = float or double): the step at inputs drawn from the envelope as
/// fractions of each box, every traced value against its bound.
template <class T>
class certified_float_step {
public:
  certified_float_step(const scenario& sc, const std::string& scalar)
      : off_(prepare_controller(sc.problem)), cd_(make_controller_data<T>(off_)),
        data_(proofs::collect(sc, parse_scalar_name(scalar))),
        bounds_(proofs::derive(data_, *proofs::propose_dual(data_))), table_(bounds_) {}

  [[nodiscard]] const proofs::step_data& data() const { return data_; }
  [[nodiscard]] const proofs::derivation& bounds() const { return bounds_; }
  [[nodiscard]] std::size_t inputs() const {
    return 2 * data_.xm.size() + data_.r.size() + data_.u_prev.size();
  }

  // t in [0, 1] per input: xm, xm - xm_prev, r, u(k-1), each lo + t (hi - lo) rounded into T
  // (t = 0 and 1 are the box's ends). Returns the first value outside its bound, or "" (also
  // when the stored xm(k) - xm(k-1) falls outside its box: no envelope point).
  std::string run(const std::vector<double>& t) {
    const step_dims& d = cd_.solver.dims;
    std::size_t at = 0;
    const auto draw = [&](const interval& b) {
      const double lo = proofs::to_double(b.lo), hi = proofs::to_double(b.hi);
      const double f = t[at++];
      const T v = static_cast<T>(f <= 0 ? lo : f >= 1 ? hi : lo + f * (hi - lo));
      return std::clamp(v, static_cast<T>(lo), static_cast<T>(hi));
    };
    std::vector<T> xm, xm_prev, rv, up;
    for (const interval& b : data_.xm) xm.push_back(draw(b));
    for (std::size_t i = 0; i < data_.dx.size(); ++i) {
      // xm(k-1) near xm - dx, moved a value at a time until the stored difference is in the box
      const interval& box = data_.dx[i];
      T prev = xm[i] - draw(box);
      const auto stored = [&] { return rational(static_cast<double>(T(xm[i] - prev))); };
      for (int k = 0; k < 8 && (stored() < box.lo || box.hi < stored()); ++k)
        prev = std::nextafter(prev, stored() < box.lo ? -std::numeric_limits<T>::infinity()
                                                      : std::numeric_limits<T>::infinity());
      if (stored() < box.lo || box.hi < stored()) {
        ++skipped;
        return "";
      }
      xm_prev.push_back(prev);
    }
    for (const interval& b : data_.r) rv.push_back(draw(b));
    for (const interval& b : data_.u_prev) up.push_back(draw(b));
    hildreth_workspace<T> ws(d);
    std::vector<T> x(static_cast<std::size_t>(d.nx())), u(static_cast<std::size_t>(d.p)),
        du(static_cast<std::size_t>(d.p));
    const controller_buffers<T> b{ws.buffers(), x.data(), xm_prev.data(),
                                  up.data(),    u.data(), du.data()};
    float_entry_trace trace(d);
    trace.start();
    (void)controller_step(cd_.view(), b, xm.data(), rv.data(), trace);
    for (const auto& e : trace.seen) {
      const auto it = table_.by_entry.find({to_string(e.q), e.index});
      if (it == table_.by_entry.end()) return std::string(to_string(e.q)) + ": no bound";
      if (!std::isfinite(e.value)) return std::string(to_string(e.q)) + ": not finite";
      const rational v(e.value);
      if (v < it->second.lo || it->second.hi < v)
        return std::string(to_string(e.q)) + "[" + std::to_string(e.index + 1) +
               "] = " + std::to_string(e.value) + " outside [" +
               std::to_string(proofs::to_double(it->second.lo)) + ", " +
               std::to_string(proofs::to_double(it->second.hi)) + "]";
    }
    ++steps;
    return "";
  }

  int steps = 0;
  int skipped = 0; ///< inputs where no xm(k-1) gives a stored difference inside its box

private:
  controller_offline off_;
  controller_data<T> cd_;
  proofs::step_data data_;
  proofs::derivation bounds_;
  bound_table table_;
};

} // namespace qmpc::test
