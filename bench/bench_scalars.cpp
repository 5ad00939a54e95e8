// Basic operations and a 36-element dot product per scalar type, on the host. Report figures as
// ratios to double measured in one run (the machine is shared: absolute times mean little).
//   build/release/bench/bench_scalars --benchmark_min_time=0.2
// The last two benchmarks compare the reference backend (MPFR) with cpp_bin_float<50>.

#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/reference.hpp>

#include <benchmark/benchmark.h>
#include <boost/multiprecision/cpp_bin_float.hpp>

#include <array>
#include <cmath>

namespace {

using namespace qmpc;

template <class T>
std::array<T, 36> sample(double phase) {
  std::array<T, 36> v{};
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = scalar_traits<T>::from_double(std::sin(phase + static_cast<double>(i)) * 1.3);
  return v;
}

template <class T>
void add(benchmark::State& state) {
  const auto a = sample<T>(0.1);
  const auto b = sample<T>(0.7);
  for (auto _ : state) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      T r = a[i] + b[i];
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.size()));
}

template <class T>
void mul(benchmark::State& state) {
  const auto a = sample<T>(0.2);
  const auto b = sample<T>(0.9);
  for (auto _ : state) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      T r = a[i] * b[i];
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.size()));
}

template <class T>
void div(benchmark::State& state) {
  const auto a = sample<T>(0.3);
  auto b = sample<T>(1.1);
  for (auto& x : b) x = x + scalar_traits<T>::from_double(2.0); // away from zero
  for (auto _ : state) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      T r = a[i] / b[i];
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.size()));
}

template <class T>
void dot36(benchmark::State& state) {
  const auto a = sample<T>(0.4);
  const auto b = sample<T>(1.3);
  for (auto _ : state) {
    auto acc = scalar_traits<T>::zero_accumulator();
    for (std::size_t i = 0; i < a.size(); ++i) scalar_traits<T>::mac(acc, a[i], b[i]);
    T r = scalar_traits<T>::round(acc);
    benchmark::DoNotOptimize(r);
  }
}

using cpp_bin_float_50 = boost::multiprecision::number<boost::multiprecision::cpp_bin_float<50>,
                                                       boost::multiprecision::et_off>;

template <class T>
void dot36_plain(benchmark::State& state) { // for backends without scalar_traits
  std::array<T, 36> a{};
  std::array<T, 36> b{};
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = T(std::sin(0.4 + static_cast<double>(i)));
    b[i] = T(std::sin(1.3 + static_cast<double>(i)));
  }
  for (auto _ : state) {
    T acc = 0;
    for (std::size_t i = 0; i < a.size(); ++i) acc += a[i] * b[i];
    benchmark::DoNotOptimize(acc);
  }
}

#define QMPC_BENCH_TYPE(T)                                                                         \
  BENCHMARK_TEMPLATE(add, T);                                                                      \
  BENCHMARK_TEMPLATE(mul, T);                                                                      \
  BENCHMARK_TEMPLATE(div, T);                                                                      \
  BENCHMARK_TEMPLATE(dot36, T)

using q15_16 = fixed<15, 16>;
using q15_16_floor = fixed<15, 16, round_floor>;
using q15_16_wrap = fixed<15, 16, round_nearest, wrap>;
using q7_8 = fixed<7, 8>;
using q31_32 = fixed<31, 32>;

QMPC_BENCH_TYPE(double);
QMPC_BENCH_TYPE(float);
QMPC_BENCH_TYPE(Eigen::half);
QMPC_BENCH_TYPE(Eigen::bfloat16);
QMPC_BENCH_TYPE(q15_16);
QMPC_BENCH_TYPE(q15_16_floor);
QMPC_BENCH_TYPE(q15_16_wrap);
QMPC_BENCH_TYPE(q7_8);
QMPC_BENCH_TYPE(q31_32);
QMPC_BENCH_TYPE(reference);
BENCHMARK_TEMPLATE(dot36_plain, reference);
BENCHMARK_TEMPLATE(dot36_plain, cpp_bin_float_50);

} // namespace

BENCHMARK_MAIN();
