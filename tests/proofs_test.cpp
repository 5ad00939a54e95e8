// Range certificates (proofs/): soundness against the step as it runs, the checker's refusal of
// tampered certificates, and the exact arithmetic it rests on.
//  - soundness: every value the instrumented step computes, at inputs drawn from the envelope
//    (its corners, RapidCheck's points, and every grid point of a small envelope), lies inside
//    the certified bound of its quantity and entry;
//  - the checker re-derives the certificate and passes it; a narrowed bound, a changed datum, a
//    smaller S_bar or a flipped verdict each fail, naming what broke;
//  - the format's rounding in the checker's exact arithmetic is the run-time twin's, operation
//    by operation.

#include "qmpc_test_paths.hpp"
#include "support/certified_step.hpp"
#include "support/read.hpp"
#include "support/run_app.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/proofs/certificate.hpp>
#include <qmpc/proofs/certify.hpp>
#include <qmpc/reports/report.hpp>
#include <qmpc/target/recommend.hpp>
#include <qmpc/verify/work.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <type_traits>

namespace qmpc::test {
namespace {

scenario quadcopter() {
  return load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
}

// A one-state plant with a small envelope whose grid is enumerable (about 3600 step inputs), on
// the constrained side (the reference is far from the state).
scenario small_plant() {
  const std::string text = R"({
    "qmpc_scenario": 1, "name": "one state, small envelope",
    "model": {"A": [[0.9]], "B": [[0.5]], "C": [[1]]},
    "horizon": {"prediction": 6, "control": 2},
    "weights": {"input_rate": [0.1]},
    "constraints": {"u_min": [-1], "u_max": [1], "du_min": [-0.2], "du_max": [0.2]},
    "state": {"xm": [0], "xm_prev": [0], "u_prev": [0]}, "reference": [0.8],
    "simulation": {"steps": 20},
    "envelope": {"state": {"min": [0], "max": [0.031]},
                 "state_increment": {"min": [0], "max": [0]},
                 "reference": {"min": [0.8], "max": [0.831]},
                 "u_prev": {"min": [0], "max": [0.031]}}})";
  return parse_scenario(text, "small_plant.json");
}

TEST(Certificate, EveryGridPointOfASmallEnvelopeStaysInsideItsBounds) {
  certified_step c(small_plant(), format_named("q7.8"));
  ASSERT_TRUE(c.bounds().dual.closes) << c.bounds().dual.reason;
  const auto box = c.boxes();
  std::vector<std::int64_t> v(box.size());
  std::function<void(std::size_t)> each = [&](std::size_t k) {
    if (k == box.size()) {
      const std::string bad = c.run_flat(v);
      ASSERT_EQ(bad, "");
      return;
    }
    for (std::int64_t x = box[k].first; x <= box[k].second; ++x) {
      v[k] = x;
      each(k + 1);
      if (::testing::Test::HasFatalFailure()) return;
    }
  };
  each(0);
  EXPECT_GT(c.steps, 1000);
  EXPECT_TRUE(c.bounds().overflow_free) << c.bounds().first_failure;
}

// A point of the step's envelope, corners included (each coordinate at an end of its box with
// probability 1/4), as raw integers.
std::vector<std::int64_t> draw_inputs(const certified_step& c) {
  std::vector<std::int64_t> v;
  for (const auto& [lo, hi] : c.boxes()) {
    const int pick = *rc::gen::inRange(0, 4);
    v.push_back(pick == 0 ? lo : pick == 1 ? hi : *rc::gen::inRange(lo, hi + 1));
  }
  return v;
}

// Over the quadcopter's envelope in q12.19 (the dual bound closes there): RapidCheck draws the
// inputs.
RC_GTEST_PROP(Certificate, QuadcopterStepStaysInsideItsBounds, ()) {
  static certified_step c(quadcopter(), format_named("q12.19"));
  RC_ASSERT(c.bounds().dual.closes);
  RC_ASSERT(c.run_flat(draw_inputs(c)) == std::string());
}

// q15.16 is proven by the semidefinite argument (T~ - t T + beta W^2 positive definite), and
// its stop-test norm's bound needs all 15 integer bits: the tightest of the proven formats.
RC_GTEST_PROP(Certificate, QuadcopterStepInQ15_16StaysInsideItsBounds, ()) {
  static certified_step c(quadcopter(), format_named("q15.16"));
  RC_ASSERT(c.bounds().dual.closes);
  RC_ASSERT(c.bounds().dual.split > 0);
  RC_ASSERT(c.bounds().overflow_free);
  RC_ASSERT(c.run_flat(draw_inputs(c)) == std::string());
}

// What the semidefinite argument claims, checked exactly at points other than the proof's: for
// lambda >= 0, lambda'(T~ - t T) lambda + beta (gamma_lo' lambda)^2 >= 0, at the most negative
// points a search in doubles finds for lambda'(T~ - t T) lambda / (gamma_lo' lambda)^2 (which
// is negative there: without beta the claim fails) and at random sparse points. T is computed
// here from E and M, not by the checker's code.
TEST(Certificate, TheSemidefiniteArgumentHoldsAtSearchedPoints) {
  const proofs::step_data d = proofs::collect(quadcopter(), format_named("q15.16"));
  const std::optional<proofs::dual_choice> choice = proofs::propose_dual(d);
  ASSERT_TRUE(choice.has_value());
  ASSERT_GT(choice->split, 0);
  const proofs::derivation r = proofs::derive(d, *choice);
  ASSERT_TRUE(r.dual.closes) << r.dual.reason;
  const int m = d.m;
  const int nu = d.nu;
  // T = M X with E X = M', X by Gaussian elimination written here (exact rationals)
  std::vector<std::vector<rational>> aug(static_cast<std::size_t>(nu));
  for (int i = 0; i < nu; ++i) {
    auto& row = aug[static_cast<std::size_t>(i)];
    for (int j = 0; j < nu; ++j) row.push_back(d.E(i, j));
    for (int j = 0; j < m; ++j) row.push_back(d.M(j, i));
  }
  for (int k = 0; k < nu; ++k) {
    int p = k;
    while (aug[static_cast<std::size_t>(p)][static_cast<std::size_t>(k)] == 0) ++p;
    std::swap(aug[static_cast<std::size_t>(p)], aug[static_cast<std::size_t>(k)]);
    const auto& pivot_row = aug[static_cast<std::size_t>(k)];
    for (int i = 0; i < nu; ++i) {
      if (i == k) continue;
      auto& row = aug[static_cast<std::size_t>(i)];
      const rational f = row[static_cast<std::size_t>(k)] / pivot_row[static_cast<std::size_t>(k)];
      if (f == 0) continue;
      for (std::size_t j = 0; j < row.size(); ++j) row[j] -= f * pivot_row[j];
    }
  }
  const auto X = [&](int i, int j) { // (E^-1 M')_ij
    const auto& row = aug[static_cast<std::size_t>(i)];
    return rational(row[static_cast<std::size_t>(nu + j)] / row[static_cast<std::size_t>(i)]);
  };
  std::vector<std::vector<rational>> A(static_cast<std::size_t>(m),
                                       std::vector<rational>(static_cast<std::size_t>(m)));
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      rational t = 0;
      for (int k = 0; k < nu; ++k)
        if (d.M(i, k) != 0) t += d.M(i, k) * X(k, j);
      A[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          d.Tdual(i, j) - choice->split * t;
    }
  std::vector<rational> g(r.dual.gamma_lo.begin(), r.dual.gamma_lo.end());
  const auto claim = [&](const std::vector<rational>& lam, rational& quad) {
    rational s = 0;
    quad = 0;
    for (int i = 0; i < m; ++i) {
      s += g[static_cast<std::size_t>(i)] * lam[static_cast<std::size_t>(i)];
      for (int j = 0; j < m; ++j)
        quad += lam[static_cast<std::size_t>(i)] *
                A[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] *
                lam[static_cast<std::size_t>(j)];
    }
    return quad + choice->beta * s * s;
  };
  Eigen::MatrixXd Ad(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      Ad(i, j) = proofs::to_double(A[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
  Eigen::VectorXd gd(m);
  for (int i = 0; i < m; ++i) gd(i) = proofs::to_double(g[static_cast<std::size_t>(i)]);
  std::mt19937_64 rng(20261217);
  std::cout << "seed 20261217\n";
  std::uniform_real_distribution<double> unit(0, 1);
  double most_negative = 0;
  for (int start = 0; start < 12; ++start) {
    Eigen::VectorXd l(m);
    for (int i = 0; i < m; ++i) l(i) = unit(rng) < 0.3 ? unit(rng) : 0;
    l(start % m) += 1;
    for (int it = 0; it < 3000; ++it) { // projected gradient on the ratio, scale kept at g'l = 1
      l /= gd.dot(l);
      const double q = l.dot(Ad * l);
      const Eigen::VectorXd grad = 2 * Ad * l - 2 * q * gd;
      l = (l - 0.5 * grad).cwiseMax(0.0);
      if (gd.dot(l) <= 0) break;
    }
    if (gd.dot(l) <= 0) continue;
    l /= gd.dot(l);
    std::vector<rational> lam(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) lam[static_cast<std::size_t>(i)] = rational(l(i));
    rational quad;
    EXPECT_GE(claim(lam, quad), 0) << "start " << start;
    most_negative = std::min(most_negative, proofs::to_double(quad));
  }
  EXPECT_LT(most_negative, 0) << "the search found no point where beta is needed";
  for (int k = 0; k < 200; ++k) {
    std::vector<rational> lam(static_cast<std::size_t>(m));
    for (int j = 0; j < 4; ++j)
      lam[static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(m))] +=
          rational(static_cast<long>(rng() % 4096), 64);
    rational quad;
    ASSERT_GE(claim(lam, quad), 0) << "sample " << k;
  }
}

TEST(Certificate, TheCheckerPassesWhatCertifyWrites) {
  proofs::certify_options o;
  o.samples = 16;
  o.corners = false;
  o.word = 16; // every split of a 16-bit word: none proven (the closing needs finer fractions)
  const proofs::certify_result r = proofs::certify(quadcopter(), format_named("q31.32"), o);
  EXPECT_TRUE(r.bounds.overflow_free) << r.bounds.first_failure;
  EXPECT_EQ(r.outside, 0U) << r.first_outside;
  const proofs::check_outcome c = proofs::check(proofs::certificate_json(r));
  EXPECT_TRUE(c.pass) << c.summary;
  EXPECT_TRUE(c.overflow_free);
  ASSERT_EQ(r.word.size(), 15U);
  EXPECT_FALSE(r.smallest.has_value());
  // the closed loop's first step (rest, a rate step of (2, -1, 0.5)) is infeasible after 40
  // sweeps in every format: no distance bound there; an unconstrained step has one
  ASSERT_EQ(r.loop.size(), 150U);
  EXPECT_FALSE(r.loop.front().distance_bound.has_value());
  EXPECT_GT(proofs::to_double(r.loop.front().violation), 0.1);
}

class Tampered : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    proofs::certify_options o;
    o.samples = 0;
    o.corners = false;
    cert_ = new nlohmann::json(
        proofs::certificate_json(proofs::certify(quadcopter(), format_named("q31.32"), o)));
  }
  static void TearDownTestSuite() { delete cert_; }
  static nlohmann::json copy() { return *cert_; }
  static const nlohmann::json* cert_;
};
const nlohmann::json* Tampered::cert_ = nullptr;

std::string failures_of(const nlohmann::json& j) {
  const proofs::check_outcome c = proofs::check(j);
  std::string all;
  for (const auto& f : c.failures) all += f + "\n";
  return c.pass ? "" : all;
}

TEST_F(Tampered, ANarrowedBoundIsRejectedByName) {
  nlohmann::json j = copy();
  for (auto& b : j["bounds"])
    if (b["quantity"] == "lambda" && b["index"] == 4) {
      const rational hi = proofs::parse_rational(b["max"].get<std::string>());
      b["max"] = proofs::to_string(rational(hi / 2));
    }
  EXPECT_NE(failures_of(j).find("bound lambda[5]: the stated max"), std::string::npos)
      << failures_of(j);
}

TEST_F(Tampered, AChangedDatumIsRejectedByName) {
  nlohmann::json j = copy();
  j["rounded"]["Tdual"][2][7] = j["rounded"]["Tdual"][2][7].get<std::int64_t>() + 1;
  EXPECT_NE(failures_of(j).find("rounded.Tdual(3, 8)"), std::string::npos) << failures_of(j);
  nlohmann::json k = copy();
  k["exact"]["E"][0][0] =
      proofs::to_string(proofs::parse_rational(k["exact"]["E"][0][0].get<std::string>()) + 1);
  EXPECT_NE(failures_of(k), "");
}

TEST_F(Tampered, ASmallerSBarOrAFlippedVerdictIsRejected) {
  nlohmann::json j = copy();
  const rational s = proofs::parse_rational(j["dual"]["s_bar"].get<std::string>());
  j["dual"]["s_bar"] = proofs::to_string(rational(s / 2));
  EXPECT_NE(failures_of(j).find("dual.s_bar"), std::string::npos) << failures_of(j);
  nlohmann::json k = copy();
  k["verdict"]["overflow_free"] = false;
  EXPECT_NE(failures_of(k).find("verdict"), std::string::npos) << failures_of(k);
  nlohmann::json g = copy();
  g["dual"]["gamma_lo"][0] = "1";
  EXPECT_NE(failures_of(g).find("dual.gamma_lo[1]"), std::string::npos) << failures_of(g);
  nlohmann::json o = copy();
  o["optimality"]["steps"][0]["gap"] = "0";
  EXPECT_NE(failures_of(o).find("gap"), std::string::npos) << failures_of(o);
}

// q15.16's certificate rests on the semidefinite argument: a smaller beta, or t moved to 1
// (where the same beta is far too small), no longer proves T~ - t T + beta W^2 definite.
TEST(Certificate, ASmallerBetaOrAnotherSplitIsRejected) {
  proofs::certify_options o;
  o.samples = 0;
  o.corners = false;
  const nlohmann::json cert =
      proofs::certificate_json(proofs::certify(quadcopter(), format_named("q15.16"), o));
  ASSERT_EQ(cert["dual"]["argument"], "semidefinite");
  ASSERT_EQ(failures_of(cert), "");
  nlohmann::json j = cert;
  const rational beta = proofs::parse_rational(j["dual"]["beta"].get<std::string>());
  j["dual"]["beta"] = proofs::to_string(rational(beta / 2));
  EXPECT_NE(failures_of(j).find("is not positive definite"), std::string::npos) << failures_of(j);
  nlohmann::json k = cert;
  k["dual"]["split"] = "1";
  EXPECT_NE(failures_of(k).find("is not positive definite"), std::string::npos) << failures_of(k);
  nlohmann::json e = cert; // the entrywise argument does not close here
  e["dual"]["split"] = "0";
  EXPECT_NE(failures_of(e).find("dual.s_bar: the bound does not close"), std::string::npos)
      << failures_of(e);
}

TEST_F(Tampered, AMissingFieldIsOneLineNamingIt) {
  nlohmann::json j = copy();
  j["rounded"].erase("EinvMt");
  EXPECT_NE(failures_of(j).find("rounded.EinvMt: missing"), std::string::npos) << failures_of(j);
}

// The checker's rounding of an exact product is the twin's multiply, for every rounding mode.
TEST(Certificate, ExactRoundingIsTheFormatsOwn) {
  std::mt19937_64 rng(20261216);
  std::cout << "seed 20261216\n";
  for (const char* name : {"q15.16", "q7.24:floor", "q3.12:even", "q0.15:floor:wrap"}) {
    const qformat f = format_named(name);
    const qformat_context ctx(f);
    const qformat_scope scope(ctx);
    const proofs::qformat_exact e = proofs::exact_format(f);
    const std::int64_t top = ctx.max_raw() >> (f.integer_bits / 2 + 1);
    for (int k = 0; k < 2000; ++k) {
      const auto a =
          static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(2 * top + 1)) - top;
      const auto b =
          static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(2 * top + 1)) - top;
      const qvalue p = qvalue::from_raw(a) * qvalue::from_raw(b);
      const rational exact = e.value(a) * e.value(b);
      ASSERT_EQ(e.value(p.raw()), e.round(exact)) << name << " " << a << " * " << b;
      ASSERT_LE(proofs::abs_of(e.round(exact) - exact), e.rounding_error());
    }
  }
}

// Binary floating point in the checker's exact arithmetic against the hardware: a product, a
// sum and a quotient of two floats (normal, subnormal and near overflow) rounded by the
// certificate's rounding is what float and double arithmetic computes, and the bit patterns are
// the IEEE ones.
template <class T>
void binary_against_hardware(const proofs::qformat_exact& e, std::mt19937_64& rng) {
  using bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
  const auto draw = [&] {
    T v;
    do {
      const int kind = static_cast<int>(rng() % 4);
      if (kind == 0) { // any finite pattern
        v = std::bit_cast<T>(static_cast<bits>(rng()));
      } else { // near 1, near the subnormals, or near overflow
        const int exp = kind == 1   ? 0
                        : kind == 2 ? std::numeric_limits<T>::min_exponent - 2
                                    : std::numeric_limits<T>::max_exponent / 2 - 1;
        v = std::ldexp(static_cast<T>(1) + static_cast<T>(rng() % 1000) / 1000,
                       exp - static_cast<int>(rng() % 8));
        if (rng() % 2 != 0) v = -v;
      }
    } while (!std::isfinite(v));
    return v;
  };
  for (int k = 0; k < 3000; ++k) {
    const T a = draw(), b = draw();
    const rational ra(static_cast<double>(a)), rb(static_cast<double>(b));
    ASSERT_EQ(e.raw(ra), proofs::integer(std::bit_cast<bits>(a))) << a;
    ASSERT_EQ(e.value(proofs::integer(std::bit_cast<bits>(a))), ra) << a;
    const auto expect = [&](T hw, const rational& exact, const char* op) {
      if (!std::isfinite(hw)) return; // overflow: the certificate's range check
      ASSERT_EQ(e.round(exact), rational(static_cast<double>(hw))) << a << " " << op << " " << b;
      ASSERT_LE(proofs::abs_of(e.round(exact) - exact),
                e.unit_roundoff() * proofs::abs_of(exact) + e.rounding_error());
    };
    expect(a * b, ra * rb, "*");
    expect(a + b, ra + rb, "+");
    if (b != 0) expect(a / b, ra / rb, "/");
  }
}

TEST(Certificate, BinaryRoundingIsTheHardwares) {
  std::mt19937_64 rng(20261217);
  std::cout << "seed 20261217\n";
  const std::optional<proofs::qformat_exact> f32 = proofs::exact_format(parse_scalar_name("f32"));
  const std::optional<proofs::qformat_exact> f64 = proofs::exact_format(parse_scalar_name("f64"));
  ASSERT_TRUE(f32 && f64);
  binary_against_hardware<float>(*f32, rng);
  binary_against_hardware<double>(*f64, rng);
  // hand-derived: ties to even, the smallest subnormal, the largest value, a pattern of inf
  EXPECT_EQ(f32->round(1 + proofs::pow2(-24)), rational(1));
  EXPECT_EQ(f32->round(1 + 3 * proofs::pow2(-24)), 1 + proofs::pow2(-22));
  EXPECT_EQ(f32->lsb(), proofs::pow2(-149));
  EXPECT_EQ(f32->round(proofs::pow2(-150)), rational(0));
  EXPECT_EQ(f32->round(3 * proofs::pow2(-151)), proofs::pow2(-149));
  EXPECT_EQ(proofs::to_double(f32->highest()),
            static_cast<double>(std::numeric_limits<float>::max()));
  EXPECT_EQ(f32->raw(rational(-2)), proofs::integer(0xc0000000U));
  EXPECT_THROW((void)f32->value(proofs::integer(0x7f800000U)), std::invalid_argument);
  EXPECT_THROW((void)f32->raw(rational(1, 3)), std::invalid_argument);
  EXPECT_EQ(f32->name(), "f32");
  EXPECT_EQ(f64->name(), "f64");
  EXPECT_EQ(f32->integer_bits_needed(-1, 1), -1);
  EXPECT_FALSE(proofs::exact_format(parse_scalar_name("f16")).has_value());
}

// f32 and f64 over the quadcopter's envelope: the certificate closes, every value the step
// stores at RapidCheck's points (corners included) lies inside its bound.
std::vector<double> draw_fractions(std::size_t n) {
  std::vector<double> t;
  for (std::size_t i = 0; i < n; ++i) {
    const int pick = *rc::gen::inRange(0, 4);
    t.push_back(pick == 0   ? 0.0
                : pick == 1 ? 1.0
                            : *rc::gen::inRange(0, 1 << 20) / double(1 << 20));
  }
  return t;
}

RC_GTEST_PROP(Certificate, QuadcopterStepInF32StaysInsideItsBounds, ()) {
  static certified_float_step<float> c(quadcopter(), "f32");
  RC_ASSERT(c.bounds().dual.closes);
  RC_ASSERT(c.bounds().overflow_free);
  RC_ASSERT(c.run(draw_fractions(c.inputs())) == std::string());
}

RC_GTEST_PROP(Certificate, QuadcopterStepInF64StaysInsideItsBounds, ()) {
  static certified_float_step<double> c(quadcopter(), "f64");
  RC_ASSERT(c.bounds().dual.closes);
  RC_ASSERT(c.bounds().overflow_free);
  RC_ASSERT(c.run(draw_fractions(c.inputs())) == std::string());
}

// The envelope's corners are step inputs too in floating point: an xm(k-1) is found for each
// at which the stored increment is the corner's (or inside the box), and every value there lies
// inside its bound.
template <class T>
void corners_inside(const char* name) {
  certified_float_step<T> c(quadcopter(), name);
  std::mt19937_64 rng(20261218);
  for (int k = 0; k < 100; ++k) {
    std::vector<double> t;
    for (std::size_t i = 0; i < c.inputs(); ++i) t.push_back(static_cast<double>(rng() % 2));
    ASSERT_EQ(c.run(t), "") << name;
  }
  EXPECT_GE(c.steps, 95) << name << ": " << c.skipped << " corners skipped";
}

TEST(Certificate, FloatCornersAreStepInputsInsideTheirBounds) {
  std::cout << "seed 20261218\n";
  corners_inside<float>("f32");
  corners_inside<double>("f64");
}

// f32's certificate through the checker: it passes, a narrowed bound and a datum one bit off
// each fail by name, and f32's bounds are far tighter than q15.16's where both are derived.
TEST(Certificate, TheCheckerPassesAndRefusesFloatCertificates) {
  proofs::certify_options o;
  o.samples = 16;
  o.corners = false;
  const proofs::certify_result r = proofs::certify(quadcopter(), parse_scalar_name("f32"), o);
  EXPECT_TRUE(r.bounds.overflow_free) << r.bounds.first_failure;
  EXPECT_EQ(r.outside, 0U) << r.first_outside;
  EXPECT_TRUE(r.data.incremental);
  const nlohmann::json cert = proofs::certificate_json(r);
  EXPECT_EQ(cert["format"]["name"], "f32");
  EXPECT_EQ(cert["step"]["dual_update"], "incremental");
  ASSERT_EQ(failures_of(cert), "");
  nlohmann::json j = cert;
  for (auto& b : j["bounds"])
    if (b["quantity"] == "w" && b["index"] == 2) {
      const rational lo = proofs::parse_rational(b["min"].get<std::string>());
      b["min"] = proofs::to_string(rational(lo / 2));
    }
  EXPECT_NE(failures_of(j).find("bound w[3]: the stated min"), std::string::npos) << failures_of(j);
  nlohmann::json k = cert;
  // (a diagonal entry: nonzero, and T~ stays symmetric; the next float up)
  k["rounded"]["Tdual"][2][2] = k["rounded"]["Tdual"][2][2].get<std::uint64_t>() + 1;
  EXPECT_NE(failures_of(k).find("rounded.Tdual(3, 3)"), std::string::npos) << failures_of(k);
  nlohmann::json u = cert;
  u["step"]["dual_update"] = "full"; // a full sum has less error: the stated bounds still hold
  EXPECT_EQ(failures_of(u), "");
  nlohmann::json m = cert;
  m["step"].erase("dual_update");
  EXPECT_NE(failures_of(m).find("step.dual_update: missing"), std::string::npos);
  // the tightness ratios are reported for every traced class
  int traced = 0;
  for (const proofs::tightness& t : r.tight)
    if (t.observed > 0) {
      ++traced;
      EXPECT_GE(t.ratio(), 1.0) << t.quantity;
    }
  EXPECT_GE(traced, 8);
}

// A binary format's rounding bounds hold below a budget (largest_budget): f32 on the
// quadcopter, m + n + 2q + p = 36 + 3 + 6 + 3 = 48 updates a sweep, holds while N 48 2^-24 <
// 1/2, N < 2^23 / 48 = 174762.67; f64 while N < 2^52 / 48 = 93824992236885.33. The checker
// refuses data with one sweep more, naming step.max_sweeps; certify refuses the scenario, naming
// its solver.max_sweeps, exit 2 and nothing written, as for a remedy it does not cover.
TEST(Certificate, AFloatBudgetBeyondTheRoundingBoundsIsRefusedByName) {
  const scenario q = quadcopter();
  proofs::step_data d = proofs::collect(q, parse_scalar_name("f32"));
  ASSERT_EQ(d.m + d.n + 2 * d.q + d.p, 48);
  EXPECT_EQ(proofs::largest_budget(d), std::optional<std::int64_t>(174762));
  EXPECT_EQ(174762 * 48, (1 << 23) - 32); // below 2^23; one sweep more is 2^23 + 16
  EXPECT_EQ(proofs::largest_budget(proofs::collect(q, parse_scalar_name("f64"))),
            std::optional<std::int64_t>(93824992236885));
  EXPECT_EQ(proofs::largest_budget(proofs::collect(q, format_named("q15.16"))), std::nullopt);
  d.max_sweeps = 174762;
  EXPECT_NO_THROW((void)proofs::derive(d, proofs::dual_choice{}));
  d.max_sweeps = 174763;
  try {
    (void)proofs::derive(d, proofs::dual_choice{});
    ADD_FAILURE() << "derived with a budget beyond the rounding bounds";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("step.max_sweeps: expected at most 174762 sweeps in f32 (", 0),
        0U)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("), found 174763"), std::string::npos) << e.what();
  }
  std::string text = read(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  const std::string from = "\"max_sweeps\": 40";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "\"max_sweeps\": 174763");
  const std::string sc = std::string(QMPC_TEST_TMP) + "/quadcopter_174763_sweeps.json";
  std::ofstream(sc) << text;
  const std::string file = std::string(QMPC_TEST_TMP) + "/cert_f32_174763.json";
  std::filesystem::remove(file);
  const outcome refused = run_qmpc({"certify", sc, "--scalar", "f32", "--out", file});
  EXPECT_EQ(refused.code, 2);
  EXPECT_EQ(refused.out, "");
  EXPECT_EQ(refused.err, "qmpc: " + sc +
                             ": solver.max_sweeps: expected at most 174762 sweeps for a "
                             "certificate in f32 (beyond, the budget's updates times f32's unit "
                             "roundoff reach 1/2, where its rounding bounds fail), found 174763\n");
  EXPECT_FALSE(std::filesystem::exists(file));
  // bad input before the work cap: a cap cannot help here
  const outcome capped =
      run_qmpc({"certify", sc, "--scalar", "f32", "--out", file, "--max-work", "1"});
  EXPECT_EQ(capped.code, 2);
  EXPECT_EQ(capped.err, refused.err);
}

// A certificate file's budget within f64's limit but beyond an int's product with the rows
// (2^31 - 1 sweeps of 36 rows) is re-derived without overflow and fails on its bounds; one beyond
// an int is refused by name, not narrowed.
TEST(Certificate, TheCheckerTakesAnyBudgetAFileStates) {
  proofs::certify_options o;
  o.samples = 0;
  o.corners = false;
  const proofs::certify_result r = proofs::certify(quadcopter(), parse_scalar_name("f64"), o);
  const nlohmann::json cert = proofs::certificate_json(r);
  ASSERT_EQ(failures_of(cert), "");
  nlohmann::json big = cert;
  big["step"]["max_sweeps"] = 2147483647;
  const std::string f = failures_of(big);
  EXPECT_NE(f, "");
  EXPECT_EQ(f.find("max_sweeps: expected"), std::string::npos) << f;
  nlohmann::json beyond = cert;
  beyond["step"]["max_sweeps"] = 1099511627776;
  EXPECT_NE(failures_of(beyond).find("step.max_sweeps: expected an integer from -2147483648 to "
                                     "2147483647, found 1099511627776"),
            std::string::npos)
      << failures_of(beyond);
}

// The bound on the step runs of certify (verify::estimate_certify), derived by hand for the
// quadcopter: the seed's step at the full budget is 57213 multiply-accumulates (as
// Cli.MaxWorkRefusesARunBeforeItStarts derives it), each closed-loop step's a-posteriori
// judgement 1279 (F: 9 x 9 = 81; gamma: 36 x 9 = 324; J and z' H z: 2 x 9 x 10 = 180; J's halves:
// 9; z and the rows' violations: 2 x 36 x 9 = 648; lambda' gamma: 36; the dual's half: 1), its
// distance bound 3 and two refinements of 5, and the self-check's judgement and test, 1279 + 3:
// 2574 a loop step. The defaults sample the envelope's 4096 corners (12 entries) and 256
// interior points before the loop's 150 steps: (4352 + 150) 57213 + 150 x 2574 = 257959026.
TEST(Certificate, MaxWorkBoundsEveryStepItRuns) {
  const scenario q = quadcopter();
  proofs::certify_options o;
  EXPECT_EQ(proofs::sampled_inputs(q, o), 4352U);
  const verify::work_estimate w = verify::estimate_certify(q, proofs::sampled_inputs(q, o), true);
  EXPECT_EQ(w.macs, 257959026.0);
  EXPECT_EQ(w.describe(), "at most 2.6e+08 multiply-accumulates in 4352 QP solves and 1 closed "
                          "loop (150 steps)");
  EXPECT_EQ(proofs::sampled_inputs(q, proofs::range_summary_options()), 64U);
  // no corners and 8 samples: 158 x 57213 + 386100 = 9425754, from both sides
  const std::string sc = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  const std::string file = std::string(QMPC_TEST_TMP) + "/cert_max_work.json";
  std::filesystem::remove(file);
  const std::vector<std::string> args = {"certify",   sc,   "--no-corners",
                                         "--samples", "8",  "--no-word-search",
                                         "--out",     file, "--max-work"};
  std::vector<std::string> refused_args = args;
  refused_args.push_back("9425753");
  const outcome refused = run_qmpc(refused_args);
  EXPECT_EQ(refused.code, 2);
  EXPECT_EQ(refused.out, "");
  EXPECT_EQ(refused.err,
            "qmpc: --max-work: expected at most 9.4e+06 multiply-accumulates, and this "
            "run may take at most 9.4e+06 multiply-accumulates in 8 QP solves and 1 "
            "closed loop (150 steps); lower --samples or the scenario's "
            "solver.max_sweeps (or leave the corners out with --no-corners), or raise "
            "--max-work\n");
  EXPECT_FALSE(std::filesystem::exists(file));
  std::vector<std::string> ok_args = args;
  ok_args.push_back("9425754");
  const outcome ok = run_qmpc(ok_args);
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(std::filesystem::exists(file));
  // a report's bound counts the certified ranges of each representation a certificate covers
  // (f64 here, not mp50): 64 sampled steps and the 150 of the loop, with no self-check (1292 a
  // loop step)
  reports::report_settings s;
  s.scalars = {"f64", "mp50"};
  s.precision_sweep = {};
  scenario bare = q;
  bare.envelope.reset();
  const verify::work_estimate with = reports::estimate_report({{q, ""}}, s);
  const verify::work_estimate without = reports::estimate_report({{bare, ""}}, s);
  EXPECT_EQ(with.macs - without.macs, 214 * 57213.0 + 150 * 1292.0);
  EXPECT_EQ(with.qps - without.qps, 64U);
  EXPECT_EQ(with.loops - without.loops, 1U);
  EXPECT_EQ(with.steps - without.steps, 150U);
}

TEST(Certificate, ExactArithmeticHandDerived) {
  EXPECT_EQ(proofs::parse_rational("-1.25e-1"), rational(-1, 8));
  EXPECT_EQ(proofs::parse_rational("6/8"), rational(3, 4));
  EXPECT_THROW((void)proofs::parse_rational("1/0"), std::invalid_argument);
  proofs::rmatrix a(2, 2);
  a(0, 0) = 4;
  a(0, 1) = 2;
  a(1, 0) = 2;
  a(1, 1) = 3; // inverse 1/8 [3 -2; -2 4]
  const proofs::rmatrix inv = proofs::inverse(a);
  EXPECT_EQ(inv(0, 0), rational(3, 8));
  EXPECT_EQ(inv(0, 1), rational(-1, 4));
  EXPECT_EQ(inv(1, 1), rational(1, 2));
  EXPECT_TRUE(proofs::positive_definite(a));
  EXPECT_TRUE(proofs::eigen_lower_bound(a, rational(1))); // eigenvalues 3.5 -+ sqrt(4.25)
  EXPECT_FALSE(proofs::eigen_lower_bound(a, rational(3, 2)));
  proofs::qformat_exact q{3, 4, proofs::rounding::nearest, proofs::overflow::saturate};
  EXPECT_EQ(q.highest(), rational(127, 16));
  EXPECT_EQ(q.integer_bits_needed(rational(-9), rational(1)), 4);
  EXPECT_EQ(q.integer_bits_needed(rational(0), rational(15, 16)), 0);
}

// The largest v' P v over a box's corners (the dual bound's offset, max_dual_offset), walked in
// Gray-code order, against every corner summed afresh: random rational P (not symmetric) and
// boxes with negative, zero-width and one-signed ranges; and by hand, P = diag(1, -1) on
// [-1, 2] x [0, 3] has corners 1, 4, -8, -5, and -I on [1, 2] none above 0.
TEST(Certificate, TheCornerMaximumIsTheLargestOfEveryCorner) {
  proofs::rmatrix d(2, 2);
  d(0, 0) = 1;
  d(1, 1) = -1;
  EXPECT_EQ(proofs::max_quadratic_at_corners(d, {{-1, 2}, {0, 3}}), rational(4));
  proofs::rmatrix neg(1, 1);
  neg(0, 0) = -1;
  EXPECT_EQ(proofs::max_quadratic_at_corners(neg, {{1, 2}}), rational(0));
  const std::uint64_t seed = 20261222;
  std::cout << "seed " << seed << "\n";
  std::mt19937_64 rng(seed);
  const auto small = [&](int range) {
    return rational(static_cast<long>(rng() % static_cast<std::uint64_t>(2 * range + 1)) - range,
                    static_cast<long>(1 + rng() % 7));
  };
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 6;
    proofs::rmatrix P(n, n);
    for (auto& x : P.v) x = small(9);
    std::vector<proofs::interval> box(static_cast<std::size_t>(n));
    for (auto& b : box) {
      const rational a = small(5), c = rng() % 4 == 0 ? a : small(5);
      b = {proofs::min_of(a, c), proofs::max_of(a, c)};
    }
    rational expected = 0;
    for (unsigned long corner = 0; corner < (1UL << n); ++corner) {
      rational s = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const auto end = [&](int k) -> const rational& {
            const auto& b = box[static_cast<std::size_t>(k)];
            return ((corner >> k) & 1UL) != 0 ? b.hi : b.lo;
          };
          s += end(i) * P(i, j) * end(j);
        }
      if (s > expected) expected = s;
    }
    EXPECT_EQ(proofs::max_quadratic_at_corners(P, box), expected) << "trial " << trial;
  }
}

// The integer bits a value needs, as check says it (in double), against the exact count: the
// smallest I with -2^I <= v <= 2^I - 2^-F. Values at and next to each format's ends, and a
// spread of others.
TEST(Certificate, IntegerBitsNeededAgreesWithTheExactCount) {
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> mag(-30.0, 30.0);
  for (const int F : {0, 1, 8, 14, 16, 24, 31, 32, 48}) {
    qformat q;
    q.fraction_bits = F;
    const proofs::qformat_exact e{0, F, proofs::rounding::nearest, proofs::overflow::saturate};
    std::vector<double> values = {0.0, -0.0, 1e-300, -1e-300};
    for (int I = 0; I <= 40; ++I) {
      const double top = std::ldexp(1.0, I);
      for (const double v : {top, -top, top - std::ldexp(1.0, -F), top - std::ldexp(1.0, -F - 1),
                             std::nextafter(top, 0.0), std::nextafter(-top, -1e300),
                             std::nextafter(top - std::ldexp(1.0, -F), 0.0)})
        values.push_back(v);
    }
    for (int k = 0; k < 200; ++k) values.push_back(std::ldexp(mag(rng), static_cast<int>(k % 40)));
    for (const double v :
         {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::quiet_NaN()})
      EXPECT_EQ(q.integer_bits_needed(v), 2000) << v;
    for (const double v : values) {
      const proofs::rational x(v);
      EXPECT_EQ(q.integer_bits_needed(v), e.integer_bits_needed(x, x))
          << "v = " << std::hexfloat << v << std::defaultfloat << ", F = " << F;
    }
  }
}

// The certificate's verdicts are an enum with one word each, which every output prints and a
// report reads back from its parts; no other word reads as a verdict.
TEST(Certificate, EachVerdictReadsBackFromItsWord) {
  std::set<std::string> words;
  for (const proofs::certificate_verdict v : proofs::certificate_verdicts) {
    words.insert(proofs::to_string(v));
    EXPECT_EQ(proofs::parse_certificate_verdict(proofs::to_string(v)), v) << proofs::to_string(v);
  }
  EXPECT_EQ(words, (std::set<std::string>{"proven", "refuted", "not proven", "not certifiable"}));
  for (const char* other : {"", "Proven", "not_proven", "pass", "proven "})
    EXPECT_FALSE(proofs::parse_certificate_verdict(other).has_value()) << other;
}

TEST(Certificate, CommandLine) {
  const std::string sc = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  const std::string file = std::string(QMPC_TEST_TMP) + "/cert_q31_32.json";
  const outcome ok = run_qmpc({"certify", sc, "--scalar", "q31.32", "--no-word-search",
                               "--no-corners", "--samples", "8", "--out", file});
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("proven overflow-free in the envelope"), std::string::npos) << ok.out;
  const outcome checked = run_qmpc({"certify", "--check", file});
  EXPECT_EQ(checked.code, 0) << checked.out << checked.err;
  EXPECT_NE(checked.out.find("pass"), std::string::npos);
  // --check reads a file: the options that make one are refused beside it, by name
  for (const auto& [extra, message] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--scalar", "f32"}, "qmpc: --scalar: expected no --check with it\n"},
           {{sc}, "qmpc: scenario: expected no --check with it\n"},
           {{"--max-work", "5"}, "qmpc: --check: expected no --max-work with it\n"},
           {{"--json"}, "qmpc: --check: expected no --json with it\n"}}) {
    std::vector<std::string> args = {"certify", "--check", file};
    args.insert(args.end(), extra.begin(), extra.end());
    const outcome refused = run_qmpc(args);
    EXPECT_EQ(refused.code, 2) << message;
    EXPECT_EQ(refused.out, "");
    EXPECT_EQ(refused.err, message);
  }
  // the stop test's norm saturates at a corner of the envelope in q7.24: refuted, exit 1
  const outcome refuted =
      run_qmpc({"certify", sc, "--scalar", "q7.24", "--no-word-search", "--samples", "0"});
  EXPECT_EQ(refuted.code, 1);
  EXPECT_NE(refuted.out.find("verdict: refuted"), std::string::npos) << refuted.out;
  // a format the offline data do not fit is a finding, not bad input: exit 1, the verdict and
  // the word's splits, and no certificate written
  const std::string unfit_file = std::string(QMPC_TEST_TMP) + "/cert_q1_14.json";
  std::filesystem::remove(unfit_file);
  const outcome unfit =
      run_qmpc({"certify", sc, "--scalar", "q1.14", "--no-word-search", "--out", unfit_file});
  EXPECT_EQ(unfit.code, 1) << unfit.err;
  EXPECT_NE(unfit.out.find("verdict: not certifiable: the offline data does not fit: unconstrained "
                           "gain -E^-1 Fx: entry (1, 1) = -5.13607784370981 does not fit q1.14 "
                           "(range -2 to 1.99993896484375); the value needs 3 integer bits, q1.14 "
                           "has 1\n"),
            std::string::npos)
      << unfit.out;
  EXPECT_EQ(unfit.out.find("splits of the"), std::string::npos) << unfit.out;
  EXPECT_NE(unfit.out.find("certificate: none, nothing written to " + unfit_file),
            std::string::npos)
      << unfit.out;
  EXPECT_FALSE(std::filesystem::exists(unfit_file));
  // --json: the format, the value (as check --json names it) and the splits; a file already at
  // --out stays as it was
  std::ofstream(unfit_file) << "earlier\n";
  const outcome unfit_json =
      run_qmpc({"certify", sc, "--scalar", "q1.14", "--json", "--out", unfit_file});
  EXPECT_EQ(unfit_json.code, 1) << unfit_json.err;
  EXPECT_EQ(read(unfit_file), "earlier\n");
  const nlohmann::json uj = nlohmann::json::parse(unfit_json.out);
  EXPECT_FALSE(uj.contains("qmpc_certificate"));
  EXPECT_EQ(uj.at("format").at("name"), "q1.14");
  EXPECT_EQ(uj.at("format").at("integer_bits"), 1);
  EXPECT_EQ(uj.at("format").at("fraction_bits"), 14);
  const nlohmann::json& value = uj.at("unfit");
  EXPECT_EQ(value.at("matrix"), "unconstrained gain -E^-1 Fx");
  EXPECT_EQ(value.at("row"), 1);
  EXPECT_EQ(value.at("col"), 1);
  EXPECT_NEAR(value.at("value").get<double>(), -5.136078, 1e-6);
  EXPECT_EQ(value.at("format_highest").get<double>(), 2 - std::ldexp(1.0, -14));
  EXPECT_EQ(value.at("integer_bits_needed"), 3);
  EXPECT_EQ(value.at("integer_bits_available"), 1);
  EXPECT_EQ(uj.at("verdict").at("overflow_free"), false);
  EXPECT_EQ(uj.at("verdict").at("first_failure"),
            "the offline data does not fit: " + value.at("message").get<std::string>());
  // q0.15 to q2.13 cannot hold the gain either; none of the 16-bit word is proven
  const nlohmann::json& splits = uj.at("word").at("formats");
  ASSERT_EQ(splits.size(), 15U);
  for (std::size_t i = 0; i < splits.size(); ++i) {
    EXPECT_EQ(splits[i].at("format"), "q" + std::to_string(i) + "." + std::to_string(15 - i));
    EXPECT_EQ(splits[i].at("proven"), false);
    EXPECT_EQ(splits[i].at("why").get<std::string>().rfind("the offline data does not fit", 0) == 0,
              i <= 2)
        << splits[i];
  }
  EXPECT_TRUE(uj.at("word").at("smallest_proven").is_null());
  // q14.1: the data fit, but a diagonal entry's reciprocal rounds to 0 (entry 3, 1/T_33 below
  // half of q14.1's step of 1/2): the step cannot be run, a finding too
  EXPECT_EQ(splits[14].at("why").get<std::string>().rfind(
                "the rounded data are no step: the reciprocal of the dual Hessian's diagonal "
                "entry 3 rounds to 0",
                0),
            0U)
      << splits[14];
  const outcome no_step = run_qmpc({"certify", sc, "--scalar", "q14.1", "--no-word-search"});
  EXPECT_EQ(no_step.code, 1) << no_step.err;
  EXPECT_NE(no_step.out.find("verdict: not certifiable: the rounded data are no step: the "
                             "reciprocal of the dual Hessian's diagonal entry 3 rounds to 0\n"),
            std::string::npos)
      << no_step.out;
  // bad input: one line, exit 2
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"certify", sc, "--scalar", "f16"},
        std::vector<std::string>{"certify", sc, "--scalar", "f32", "--word", "32"},
        std::vector<std::string>{"certify",
                                 std::string(QMPC_SCENARIO_DIR) + "/wang_example_1_2.json"},
        std::vector<std::string>{"certify", "--check", file + ".missing"},
        std::vector<std::string>{"certify", "--check", "/dev/zero"}}) {
    const outcome bad = run_qmpc(args);
    EXPECT_EQ(bad.code, 2) << args[1];
    EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  }
  // a key given twice: the JSON parser would keep one of the two values without a word
  std::ofstream(file + ".twice") << R"({"qmpc_certificate": 1, "qmpc_certificate": 1})";
  const outcome twice = run_qmpc({"certify", "--check", file + ".twice"});
  EXPECT_EQ(twice.code, 2);
  EXPECT_NE(twice.err.find(".twice: qmpc_certificate: expected the key once"), std::string::npos)
      << twice.err;
  // f32: every operation rounded to nearest; no word to search
  const std::string f32_file = std::string(QMPC_TEST_TMP) + "/cert_f32.json";
  const outcome f32 = run_qmpc(
      {"certify", sc, "--scalar", "f32", "--no-corners", "--samples", "8", "--out", f32_file});
  EXPECT_EQ(f32.code, 0) << f32.err;
  EXPECT_NE(f32.out.find("in f32 over the scenario's envelope"), std::string::npos) << f32.out;
  EXPECT_NE(f32.out.find("(f32 overflows beyond 3.40282e+38)"), std::string::npos) << f32.out;
  EXPECT_EQ(f32.out.find("splits of the"), std::string::npos) << f32.out;
  const outcome f32_checked = run_qmpc({"certify", "--check", f32_file});
  EXPECT_EQ(f32_checked.code, 0) << f32_checked.out << f32_checked.err;
  std::ofstream(file + ".tampered") << "{\"qmpc_certificate\": 1}";
  const outcome broken = run_qmpc({"certify", "--check", file + ".tampered"});
  EXPECT_EQ(broken.code, 1);
  EXPECT_NE(broken.out.find("fail: format: missing"), std::string::npos) << broken.out;
}

// The report puts each certified bound (a Q format's, f64's) next to its measured range: never
// below it, and the verdict in words.
TEST(Certificate, TheReportShowsTheBoundNextToTheMeasuredRange) {
  const std::string dir = std::string(QMPC_TEST_TMP) + "/certified-report";
  const outcome o = run_qmpc({"report", std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json",
                              "--scalar", "f64", "--scalar", "q31.32", "--steps", "20",
                              "--no-precision-sweep", "--out", dir});
  ASSERT_EQ(o.code, 0) << o.err;
  std::ifstream in(dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json& reps = j.at("scenarios").at(0).at("nominal").at("representations");
  ASSERT_EQ(reps.size(), 2U);
  EXPECT_EQ(reps[0].at("certificate").at("status"), "proven");
  EXPECT_EQ(reps[1].at("certificate").at("status"), "proven");
  // (the closed loop itself leaves the envelope: its x reaches 1.93 where the envelope's state
  // box ends at 1, so the bound is compared with what was seen inside the envelope)
  for (const nlohmann::json& rep : reps) {
    int bounded = 0;
    for (const auto& q : rep.at("ranges")) {
      if (q.at("certified_max_abs").is_null() || q.at("observed_in_envelope_max_abs").is_null())
        continue;
      ++bounded;
      EXPECT_GE(q.at("certified_max_abs").get<double>(),
                q.at("observed_in_envelope_max_abs").get<double>())
          << q.dump();
    }
    EXPECT_GE(bounded, 8) << rep.at("scalar");
  }
  std::ifstream md(dir + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Range certificate of f64 over the envelope: proven overflow-free"),
            std::string::npos);
  EXPECT_NE(text.find("Range certificate of q31.32 over the envelope: proven overflow-free"),
            std::string::npos);
  EXPECT_NE(text.find("x the worst seen in the envelope)"), std::string::npos);
}

// recommend --require-proven: what a candidate is held to.
TEST(Certificate, RecommendHoldsFixedPointCandidatesToTheCertificate) {
  const scenario sc = quadcopter();
  EXPECT_EQ(target::overflow_certificate(sc, "q31.32", false), "proven");
  EXPECT_EQ(target::overflow_certificate(sc, "q15.16", false), "proven");
  EXPECT_EQ(target::overflow_certificate(sc, "q14.17", false).rfind("not proven: dlambda2", 0), 0U);
  EXPECT_EQ(
      target::overflow_certificate(sc, "q7.24", false).rfind("refuted: the step overflows", 0), 0U);
  EXPECT_EQ(target::overflow_certificate(sc, "q31.32", true).rfind("not certified", 0), 0U);
  EXPECT_EQ(target::overflow_certificate(sc, "f32", false), "proven");
  EXPECT_EQ(target::overflow_certificate(sc, "f16", false), "");
  // the unconstrained gain's largest entry is beyond q2.29's range: the step cannot be built
  const controller_offline off = prepare_controller(sc.problem);
  const Eigen::MatrixXd E = matrix_cast<double>(off.qp.E);
  const Eigen::MatrixXd Kx = -E.llt().solve(matrix_cast<double>(off.qp.Fx));
  ASSERT_GT(Kx.cwiseAbs().maxCoeff(), 4.0);
  EXPECT_EQ(
      target::overflow_certificate(sc, "q2.29", false)
          .rfind("not certifiable: the offline data does not fit: unconstrained gain -E^-1 Fx", 0),
      0U);
  scenario bare = sc;
  bare.envelope.reset();
  EXPECT_EQ(target::overflow_certificate(bare, "q31.32", false), "no envelope to certify over");
}

} // namespace
} // namespace qmpc::test
