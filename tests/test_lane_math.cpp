// The exact lanes' transcendentals against the scalar ones, bitwise, on every kernel: pow
// (src/pow_core.hpp) inside and outside its domain, and the attitude error angle's atan2
// (src/angle_core.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "batch/batch_rollout.hpp"
#include "src/angle_core.hpp"
#include "src/pow_core.hpp"
#include "tests/batch_util.hpp"

using namespace ftstune;
using namespace ftstune::batch;
using namespace ftstune::batch_test;

TEST_CASE("batch: the exact lanes' pow is bitwise the scalar pow_pos, on every kernel, inside and outside its domain",
          "[batch]") {
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> log_x(-75, 25), unit(0, 1);
  std::vector<double> x, y;
  for (int i = 0; i < 20000; ++i) {
    x.push_back(std::exp(log_x(gen)));
    y.push_back(unit(gen));
  }
  // lanes that leave the table path (std::pow) beside lanes that take it, and a ragged tail
  const double inf = std::numeric_limits<double>::infinity();
  for (double s : {0.0, 1e-310, 4.9e-324, inf, std::nan(""), 1e300, -2.0}) {
    x.push_back(s);
    y.push_back(s == 1e300 ? 3.0 : 0.5);  // 1e300^3 overflows
  }
  x.push_back(0.37);
  y.push_back(0.3);
  for (Isa isa : available_isas()) {
    std::vector<double> out(x.size());
    lane_pow(isa, x.data(), y.data(), out.data(), static_cast<long>(x.size()));
    long differ = 0;
    for (size_t i = 0; i < x.size(); ++i) differ += !same(out[i], pow_pos(x[i], y[i]));
    INFO(to_string(isa));
    CHECK(differ == 0);
  }
}

TEST_CASE("batch: the lanes' atan2 (the attitude error angle) is bitwise the scalar angle_core, on every kernel",
          "[batch]") {
  std::mt19937_64 gen(13);
  std::uniform_real_distribution<double> angle(0, M_PI), radius(0.5, 2.0), expo(-40, 0);
  std::vector<double> s, c;
  for (int i = 0; i < 20003; ++i) {
    const double a = i % 5 == 4 ? std::exp(expo(gen)) : angle(gen), r = radius(gen);
    s.push_back(std::fabs(r * std::sin(a)));
    c.push_back(r * std::cos(a));
  }
  for (auto [a, b] : {std::pair{1.0, 0.0}, {1.0, 1.0}, {1.0, -1.0}, {0x1p-600, -1.0}, {1.0, -0.0}}) s.push_back(a), c.push_back(b);
  for (Isa isa : available_isas()) {
    std::vector<double> out(s.size());
    lane_angle(isa, s.data(), c.data(), out.data(), static_cast<long>(s.size()));
    long differ = 0;
    for (size_t i = 0; i < s.size(); ++i) differ += !same(out[i], powcore::angle_core<double>(s[i], c[i]));
    INFO(to_string(isa));
    CHECK(differ == 0);
  }
}

