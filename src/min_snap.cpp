// The minimum-snap spline (src/min_snap.hpp): one sparse linear system per set of times.
#include "src/min_snap.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

namespace ftstune {

namespace {

constexpr int kCoef = MinSnapSpline::kDegree + 1;

/// d^k/dτ^k τ^m at τ = 0 or 1: m!/(m−k)! τ^(m−k).
double dpow(int m, int k, bool at_one) {
  if (m < k) return 0.0;
  if (!at_one && m != k) return 0.0;
  double f = 1.0;
  for (int j = m - k + 1; j <= m; ++j) f *= j;
  return f;
}

}  // namespace

MinSnapSpline::MinSnapSpline(std::vector<double> times, const std::vector<std::vector<double>>& values, int dims,
                             Ends ends)
    : times_(std::move(times)), dims_(dims) {
  const long N = static_cast<long>(times_.size());
  if (N < 2) throw std::invalid_argument("needs at least 2 points (got " + std::to_string(N) + ")");
  if (static_cast<long>(values.size()) != N) throw std::invalid_argument("one value per time");
  for (long i = 0; i < N; ++i) {
    if (!std::isfinite(times_[i])) throw std::invalid_argument("time " + std::to_string(i) + " is not finite");
    if (i > 0 && !(times_[i] > times_[i - 1]))
      throw std::invalid_argument("times must increase strictly (time " + std::to_string(i) + ")");
    if (static_cast<int>(values[i].size()) != dims) throw std::invalid_argument("values of the wrong size");
    for (double x : values[i])
      if (!std::isfinite(x)) throw std::invalid_argument("value " + std::to_string(i) + " is not finite");
  }
  const long n = N - 1, unknowns = kCoef * n;
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<size_t>(n * 60 + 24));
  long row = 0;
  auto c = [](long piece, int m) { return piece * kCoef + m; };
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknowns, dims);
  for (long i = 0; i < n; ++i) {  // p_i(0) = x_i, p_i(1) = x_{i+1}
    entries.emplace_back(row, c(i, 0), 1.0);
    for (int d = 0; d < dims; ++d) rhs(row, d) = values[i][d];
    ++row;
    for (int m = 0; m < kCoef; ++m) entries.emplace_back(row, c(i, m), 1.0);
    for (int d = 0; d < dims; ++d) rhs(row, d) = values[i + 1][d];
    ++row;
  }
  const int first = ends == Ends::rest ? 1 : 4;  // rest: d1..d3 = 0; natural: d4..d6 = 0
  for (int k = first; k < first + 3; ++k) {
    entries.emplace_back(row++, c(0, k), dpow(k, k, false));
    for (int m = k; m < kCoef; ++m) entries.emplace_back(row, c(n - 1, m), dpow(m, k, true));
    ++row;
  }
  for (long i = 0; i + 1 < n; ++i) {  // d^k continuous at t_{i+1}, k = 1..6, scaled by h_i^k
    const double ratio = (times_[i + 1] - times_[i]) / (times_[i + 2] - times_[i + 1]);
    for (int k = 1; k <= 6; ++k) {
      for (int m = k; m < kCoef; ++m) entries.emplace_back(row, c(i, m), dpow(m, k, true));
      entries.emplace_back(row, c(i + 1, k), -std::pow(ratio, k) * dpow(k, k, false));
      ++row;
    }
  }
  Eigen::SparseMatrix<double> A(unknowns, unknowns);
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) throw std::invalid_argument("the spline's linear system is singular");
  const Eigen::MatrixXd x = lu.solve(rhs);
  if (lu.info() != Eigen::Success || !x.allFinite())
    throw std::invalid_argument("the spline's linear system could not be solved (times too uneven?)");
  first_ = values.front();
  last_ = values.back();
  coef_.resize(static_cast<size_t>(n * dims * kCoef));
  for (long i = 0; i < n; ++i)
    for (int d = 0; d < dims; ++d)
      for (int m = 0; m < kCoef; ++m) coef_[(i * dims + d) * kCoef + m] = x(c(i, m), d);
  // the first piece's end conditions hold exactly, not to the solver's rounding (a start at rest
  // is exactly at rest: v_d(0) = 0, not 1e-15)
  for (int d = 0; d < dims; ++d)
    for (int k = first; k < first + 3; ++k) coef_[d * kCoef + k] = 0.0;
}

long MinSnapSpline::piece_of(double t) const {
  if (!(t >= times_.front())) return -1;
  if (t >= times_.back()) return pieces();
  return static_cast<long>(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
}

std::array<double, MinSnapSpline::kDerivatives + 1> MinSnapSpline::eval(double t, int d) const {
  std::array<double, kDerivatives + 1> out{};
  const long i = piece_of(t);
  if (i < 0 || i >= pieces()) {  // outside [t_0, t_n]: the first or the last point, at rest
    out[0] = i < 0 ? first_[d] : last_[d];
    return out;
  }
  const double h = times_[i + 1] - times_[i], tau = (t - times_[i]) / h;
  const double* a = &coef_[(i * dims_ + d) * kCoef];
  double scale = 1.0;
  for (int k = 0; k <= kDerivatives; ++k) {  // Horner on the k-th derivative's coefficients
    double v = 0.0;
    for (int m = kDegree; m >= k; --m) v = v * tau + a[m] * dpow(m, k, true);
    out[k] = v * scale;
    scale /= h;
  }
  return out;
}

bool MinSnapSpline::operator==(const MinSnapSpline& o) const {
  if (dims_ != o.dims_ || times_.size() != o.times_.size() || coef_.size() != o.coef_.size()) return false;
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  for (size_t i = 0; i < times_.size(); ++i)
    if (!same(times_[i], o.times_[i])) return false;
  for (size_t i = 0; i < coef_.size(); ++i)
    if (!same(coef_[i], o.coef_[i])) return false;
  for (int d = 0; d < dims_; ++d)
    if (!same(first_[d], o.first_[d]) || !same(last_[d], o.last_[d])) return false;
  return true;
}

std::vector<double> min_snap_times_for_speed(const std::vector<Vec3d>& points, double max_speed) {
  if (!(max_speed > 0) || !std::isfinite(max_speed)) throw std::invalid_argument("max_speed must be > 0");
  if (points.size() < 2) throw std::invalid_argument("needs at least 2 points");
  std::vector<double> times{0.0};
  for (size_t i = 1; i < points.size(); ++i) {
    const double d = (points[i] - points[i - 1]).norm();
    if (!(d > 0)) throw std::invalid_argument("points " + std::to_string(i - 1) + " and " + std::to_string(i) +
                                              " are equal: no time follows from their distance");
    times.push_back(times.back() + d / max_speed);
    if (!std::isfinite(times.back()) || !(times.back() > times[times.size() - 2]))
      throw std::invalid_argument("gives times that are not finite and increasing in double (max_speed too small or too "
                                  "large for these distances)");
  }
  std::vector<std::vector<double>> values;
  for (const Vec3d& p : points) values.push_back({p(0), p(1), p(2)});
  const MinSnapSpline s(times, values, 3);
  double peak = 0;
  for (long i = 0; i < s.pieces(); ++i)
    for (int j = 0; j <= 256; ++j) {
      const double t = times[i] + (times[i + 1] - times[i]) * j / 256.0;
      Vec3d v;
      for (int d = 0; d < 3; ++d) v(d) = s.eval(std::min(t, std::nextafter(times.back(), 0.0)), d)[1];
      peak = std::max(peak, v.norm());
    }
  const double alpha = peak / max_speed;  // times α·t give speeds v/α
  for (double& t : times) t *= alpha;
  for (size_t i = 1; i < times.size(); ++i)
    if (!std::isfinite(times[i]) || !(times[i] > times[i - 1]))
      throw std::invalid_argument("gives times that are not finite and increasing in double (max_speed too small or too "
                                  "large for these distances)");
  return times;
}

std::vector<double> unwrap_angles(std::vector<double> yaw) {
  for (size_t i = 1; i < yaw.size(); ++i) {
    const double step = std::remainder(yaw[i] - yaw[i - 1], 2 * M_PI);  // in [−π, π]
    yaw[i] = yaw[i - 1] + step;
  }
  return yaw;
}

}  // namespace ftstune
