#include "campaign/stats.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include <boost/math/distributions/beta.hpp>

namespace ftstune::campaign {

ProportionInterval clopper_pearson(std::uint64_t k, std::uint64_t n, double confidence) {
  if (n == 0) throw std::logic_error("clopper_pearson: n must be > 0");
  if (k > n) throw std::logic_error("clopper_pearson: k = " + std::to_string(k) + " exceeds n = " + std::to_string(n));
  if (!(confidence > 0.0 && confidence < 1.0))
    throw std::logic_error("clopper_pearson: confidence must be in (0, 1), got " + std::to_string(confidence));
  const double alpha = 1.0 - confidence;
  const double kd = static_cast<double>(k), nd = static_cast<double>(n);
  ProportionInterval r;
  r.confidence = confidence;
  r.estimate = kd / nd;
  r.lower = k == 0 ? 0.0 : boost::math::quantile(boost::math::beta_distribution<double>(kd, nd - kd + 1.0), alpha / 2);
  r.upper = k == n ? 1.0 : boost::math::quantile(boost::math::beta_distribution<double>(kd + 1.0, nd - kd), 1.0 - alpha / 2);
  return r;
}

double quantile_type7_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) throw std::logic_error("quantile_type7: no values");
  if (!(p >= 0.0 && p <= 1.0)) throw std::logic_error("quantile_type7: p must be in [0, 1], got " + std::to_string(p));
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const double fl = std::floor(h);
  const std::size_t j = static_cast<std::size_t>(fl);
  if (j + 1 >= sorted.size()) return sorted.back();
  // between equal values (two infinities among them: inf - inf would be NaN) the value itself
  if (h == fl || sorted[j] == sorted[j + 1]) return sorted[j];
  if (std::isinf(sorted[j])) return sorted[j];  // -inf below a finite value: the infinite one, never NaN
  if (std::isinf(sorted[j + 1])) return sorted[j + 1];
  return sorted[j] + (h - fl) * (sorted[j + 1] - sorted[j]);
}

std::vector<double> quantiles_type7(std::vector<double> values, const std::vector<double>& probs) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double x) { return std::isnan(x); }), values.end());
  std::sort(values.begin(), values.end());
  std::vector<double> q;
  q.reserve(probs.size());
  for (double p : probs) q.push_back(quantile_type7_sorted(values, p));
  return q;
}

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

}  // namespace ftstune::campaign
