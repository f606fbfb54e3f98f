// ftstune's own x^y (src/pow_core.hpp): its tables are what the generator makes, its constants
// are ln 2 split as the algorithm needs, it is within 0.52 ulp of the exact power (libquadmath's
// 113-bit powq) over the laws' arguments, and it is std::pow outside its domain.
#include <catch2/catch.hpp>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "src/angle_core.hpp"
#include "src/numeric.hpp"
#include "src/pow_core.hpp"
#include "src/pow_tables_gen.hpp"
#include "src/so3.hpp"

using namespace ftstune;
using namespace ftstune::powcore;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// |r − x^y| in ulps of the correctly rounded x^y.
double ulp_error(double r, double x, double y) {
  const __float128 e = powq(static_cast<__float128>(x), static_cast<__float128>(y));
  const double ed = static_cast<double>(e);
  const double ulp = std::nextafter(std::fabs(ed), INFINITY) - std::fabs(ed);
  return static_cast<double>(fabsq(static_cast<__float128>(r) - e) / ulp);
}

/// Significant bits of a double (53 minus its trailing zeros).
int significant_bits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  u = (u & ((1ULL << 52) - 1)) | (1ULL << 52);
  return 53 - __builtin_ctzll(u);
}

}  // namespace

TEST_CASE("pow: the tables are what scripts/gen_pow_tables.cpp makes", "[pow]") {
  for (int i = 0; i < kLogN; ++i) {
    const LogEntry e = log_entry(i);
    INFO("log entry " << i);
    CHECK(same_bits(kLogTable[i].invc, e.invc));
    CHECK(same_bits(kLogTable[i].logc, e.logc));
    CHECK(same_bits(kLogTable[i].logctail, e.logctail));
    CHECK(significant_bits(e.invc) <= 9);                       // z/c − 1 splits exactly
    CHECK(e.logc == std::ldexp(std::nearbyint(std::ldexp(e.logc, 43)), -43));  // a multiple of 2^-43
  }
  for (int j = 0; j < kExpN; ++j) {
    std::uint64_t tail, hi;
    exp_entry(j, tail, hi);
    INFO("exp entry " << j);
    CHECK(kExpTable[2 * j] == tail);
    CHECK(kExpTable[2 * j + 1] == hi);
  }
}

TEST_CASE("pow: the constants split ln 2 as the algorithm needs", "[pow]") {
  const __float128 ln2 = logq(static_cast<__float128>(2));
  CHECK(static_cast<double>(fabsq(static_cast<__float128>(kLn2hi) + kLn2lo - ln2)) < 0x1p-98);
  CHECK(significant_bits(kLn2hi) <= 42);  // k ln2hi exact for |k| ≤ 1024
  CHECK(static_cast<double>(fabsq(-(static_cast<__float128>(kNegLn2hiN) + kNegLn2loN) - ln2 / kExpN)) < 0x1p-99);  // kNegLn2loN ~ 2^-47 rounded
  CHECK(significant_bits(kNegLn2hiN) <= 36);  // kd ln2hi/128 exact for |kd| < 2^17
  CHECK(static_cast<double>(fabsq(static_cast<__float128>(kInvLn2N) - kExpN / ln2)) < 0x1p-45);
}

TEST_CASE("pow: within 0.52 ulp of the exact power over the laws' arguments", "[pow]") {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> log_x(-75, 25), unit(0, 1), wide(-3, 3);
  double worst = 0, worst_x = 0, worst_y = 0;
  long differ_from_libm = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    // x from 3e-33 to 7e10 (squared norms of errors and ψ), q in (0, 1) and some y in (−3, 3)
    const double x = std::exp(log_x(gen));
    const double y = i % 4 == 3 ? wide(gen) : unit(gen);
    const double r = pow_pos(x, y);
    const double e = ulp_error(r, x, y);
    if (e > worst) worst = e, worst_x = x, worst_y = y;
    differ_from_libm += !same_bits(r, std::pow(x, y));
  }
  for (int i = 0; i < n / 4; ++i) {  // near 1, where log x is tiny
    const double x = 1 + (unit(gen) - 0.5) * std::exp(-30 * unit(gen));
    const double y = unit(gen);
    const double e = ulp_error(pow_pos(x, y), x, y);
    if (e > worst) worst = e, worst_x = x, worst_y = y;
  }
  INFO("largest error " << worst << " ulp at x = " << worst_x << ", y = " << worst_y << "; differs from libm's pow in "
                        << differ_from_libm << " of " << n);
  CHECK(worst < 0.52);
  CHECK(differ_from_libm < n / 100);  // both nearly always the correctly rounded power
}

TEST_CASE("pow: exact cases, and std::pow outside the table path's domain", "[pow]") {
  CHECK(pow_pos(1.0, 0.3) == 1.0);
  CHECK(pow_pos(4.0, 0.5) == 2.0);
  CHECK(pow_pos(8.0, 1.0 / 3) == std::pow(8.0, 1.0 / 3));
  CHECK(pow_pos(0x1p-600, 0.5) == 0x1p-300);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<double, double>> outside = {
      {0.0, 0.5}, {-0.0, 0.5}, {DBL_TRUE_MIN, 0.3}, {1e-310, 0.9}, {inf, 0.4}, {nan, 0.4}, {2.0, nan},
      {2.0, inf}, {1e300, 3.0}, {1e-300, 3.0}, {DBL_MAX, 0.99}, {-2.0, 0.5}, {-8.0, 3.0}};
  for (auto [x, y] : outside) {
    INFO("x = " << x << ", y = " << y);
    const double a = pow_pos(x, y), b = std::pow(x, y);
    CHECK((same_bits(a, b) || (std::isnan(a) && std::isnan(b))));
  }
  // pow_q: 0 at x <= 0, pow_pos elsewhere
  CHECK(pow_q(0.0, 0.3) == 0.0);
  CHECK(pow_q(-1.0, 0.3) == 0.0);
  CHECK(same_bits(pow_q(0.37, 0.3), pow_pos(0.37, 0.3)));
}

TEST_CASE("pow: below 0.53 ulp where |y log x| is large and x is near 1 (the error scales with |y log x|)",
          "[pow]") {
  // x in the two table entries with c = 1, where log x ≈ r and the log1p series' truncation is
  // largest relative to log x; |y log x| from 100 to 700 (y up to ~1e5)
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> near1(0.9948, 1.0052), target(100, 699);
  double worst = 0;
  for (int i = 0; i < 100000; ++i) {
    const double x = near1(gen);
    if (x == 1.0) continue;
    const double y = target(gen) / std::fabs(std::log(x)) * (i % 2 ? 1 : -1);
    worst = std::max(worst, ulp_error(pow_pos(x, y), x, y));
  }
  // found by the review with the series to r⁸: 0.78 and 0.86 ulp
  const double a = ulp_error(pow_pos(0x1.015284810c27bp+0, 0x1.e25925b307c4p+16), 0x1.015284810c27bp+0, 0x1.e25925b307c4p+16);
  const double b = ulp_error(pow_pos(0x1.0154b472b0269p+0, 0x1.07a9d7274b6dcp+17), 0x1.0154b472b0269p+0, 0x1.07a9d7274b6dcp+17);
  INFO("largest error " << worst << " ulp; the review's two inputs " << a << ", " << b);
  CHECK(worst < 0.53);
  CHECK(a < 0.52);
  CHECK(b < 0.52);
}

TEST_CASE("so3: the Rodrigues coefficients and asin(s)/s within a few ulp of 113-bit values, across the series threshold",
          "[so3][pow]") {
  double worst_A = 0, worst_B = 0, worst_asin = 0, jump_B = 0;
  auto rel = [](double v, __float128 e) { return static_cast<double>(fabsq((v - e) / e)) / kEps; };
  for (int i = 0; i <= 20000; ++i) {
    // θ² from 1e-6 to 1 (log-spaced), densest around the threshold 1e-2
    const double t = std::pow(10.0, -6.0 + 6.0 * i / 20000);
    double A, B;
    rodrigues_coefficients(t, A, B);
    const __float128 th = sqrtq(static_cast<__float128>(t));
    worst_A = std::max(worst_A, rel(A, sinq(th) / th));
    worst_B = std::max(worst_B, rel(B, (1 - cosq(th)) / static_cast<__float128>(t)));
    if (t < kSeriesTheta2 / 4) {  // s = sin θ with s² below the threshold: asin(s)/s
      const __float128 s = sqrtq(static_cast<__float128>(t));
      worst_asin = std::max(worst_asin, rel(asin_over_s(t), asinq(s) / s));
    }
  }
  const double below = std::nextafter(kSeriesTheta2, 0.0);
  double A0, B0, A1, B1;
  rodrigues_coefficients(below, A0, B0);
  rodrigues_coefficients(kSeriesTheta2, A1, B1);
  jump_B = std::fabs(B1 - B0) / (kEps * B0);
  INFO("A " << worst_A << ", B " << worst_B << ", asin(s)/s " << worst_asin << " (units of eps); B's jump at the threshold "
            << jump_B);
  CHECK(worst_A < 4);
  CHECK(worst_B < 4);  // (1 − cos θ)/θ² alone was ~100 ulp off at θ = 0.1
  CHECK(worst_asin < 2);
  CHECK(jump_B < 4);
}

TEST_CASE("angle: atan2(s, c) for s >= 0 within 2 ulp of the exact angle, its table and constants", "[pow]") {
  for (int k = 0; k <= kAtanN; ++k) {
    double hi, lo;
    atan_entry(k, hi, lo);
    INFO("atan entry " << k);
    CHECK(same_bits(kAtanTable[2 * k], hi));
    CHECK(same_bits(kAtanTable[2 * k + 1], lo));
  }
  const __float128 pi = acosq(static_cast<__float128>(-1));
  CHECK(static_cast<double>(fabsq(static_cast<__float128>(kPiHi) + kPiLo - pi)) < 0x1p-105);
  CHECK(static_cast<double>(fabsq(static_cast<__float128>(kPi2Hi) + kPi2Lo - pi / 2)) < 0x1p-106);
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> angle(0, M_PI), radius(0.5, 2.0), expo(-40, 0);
  double worst = 0, worst_at = 0;
  for (int i = 0; i < 200000; ++i) {
    double a = i % 5 == 4 ? std::exp(expo(gen)) : angle(gen);
    if (i % 7 == 6) a = M_PI - std::exp(expo(gen));
    const double r = radius(gen), s = std::fabs(r * std::sin(a)), c = r * std::cos(a);
    if (s == 0 && c == 0) continue;
    const __float128 e = atan2q(static_cast<__float128>(s), static_cast<__float128>(c));
    const double ed = static_cast<double>(e), ulp = std::nextafter(ed, INFINITY) - ed;
    const double err = static_cast<double>(fabsq(static_cast<__float128>(angle_core<double>(s, c)) - e) / ulp);
    if (err > worst) worst = err, worst_at = a;
  }
  INFO("largest error " << worst << " ulp at angle " << worst_at);
  CHECK(worst < 2);
  CHECK(angle_core<double>(1.0, 0.0) == kPi2Hi);
  CHECK(angle_core<double>(1.0, 1.0) == 0x1.921fb54442d18p-1);
  CHECK(angle_core<double>(0x1p-600, -1.0) == kPiHi);
  CHECK(angle_core<double>(1e-300, 1.0) == 1e-300);
}
