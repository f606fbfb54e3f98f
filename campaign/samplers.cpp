#include "campaign/samplers.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ftstune::campaign {

Vec3d uniform_in_box(CounterRng& rng, const Vec3d& h) {
  Vec3d p;
  for (int k = 0; k < 3; ++k) p(k) = uniform(rng, -h(k), h(k));
  return p;
}

Vec3d uniform_in_ball(CounterRng& rng, double radius) {
  if (!(radius >= 0.0) || !std::isfinite(radius))
    throw std::logic_error("uniform_in_ball: radius must be finite and >= 0, got " + std::to_string(radius));
  return radius * uniform_in_unit_ball(rng);
}

Vec3d gaussian3(CounterRng& rng, const Vec3d& std) {
  Vec3d p;
  for (int k = 0; k < 3; ++k) p(k) = std(k) * rng.normal();
  return p;
}

Vec3d uniform_direction(CounterRng& rng) {
  for (;;) {
    const Vec3d x = uniform_in_unit_ball(rng);
    const double n2 = x.squaredNorm();
    if (n2 > 1e-12) return x / std::sqrt(n2);
  }
}

Vec3d rotation_vector_in_ball(CounterRng& rng, double max_angle) {
  if (!(max_angle >= 0.0 && max_angle <= M_PI))
    throw std::logic_error("rotation_vector_in_ball: max_angle must be in [0, pi], got " + std::to_string(max_angle));
  return uniform_in_ball(rng, max_angle);
}

Eigen::Vector4d uniform_quaternion(CounterRng& rng) {
  double x1, x2, s1, x3, x4, s2;
  do {
    x1 = 2.0 * rng.uniform() - 1.0;
    x2 = 2.0 * rng.uniform() - 1.0;
    s1 = x1 * x1 + x2 * x2;
  } while (s1 >= 1.0);
  do {
    x3 = 2.0 * rng.uniform() - 1.0;
    x4 = 2.0 * rng.uniform() - 1.0;
    s2 = x3 * x3 + x4 * x4;
  } while (s2 >= 1.0 || s2 == 0.0);
  const double f = std::sqrt((1.0 - s1) / s2);
  Eigen::Vector4d q(x1, x2, x3 * f, x4 * f);
  if (q(0) < 0) q = -q;
  return q;
}

namespace {
// θ − sin θ without cancellation for small θ (its Taylor series to θ^9 below 0.01 rad).
double theta_minus_sin(double t) {
  if (t < 1e-2) {
    const double t2 = t * t;
    return t * t2 * (1.0 / 6 - t2 * (1.0 / 120 - t2 * (1.0 / 5040 - t2 / 362880)));
  }
  return t - std::sin(t);
}
}  // namespace

Vec3d haar_rotation_within(CounterRng& rng, double max_angle) {
  if (!(max_angle > 0.0 && max_angle <= M_PI))
    throw std::logic_error("haar_rotation_within: max_angle must be in (0, pi], got " + std::to_string(max_angle));
  // The Haar angle density on SO(3) is (1 − cos θ)/π, whose integral is (θ − sin θ)/π.
  const double target = rng.uniform() * theta_minus_sin(max_angle);
  double lo = 0.0, hi = max_angle;
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (theta_minus_sin(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) * uniform_direction(rng);
}

}  // namespace ftstune::campaign
