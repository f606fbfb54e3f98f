#pragma once
// The minimum-snap spline through points at given times (trajectory = "waypoints" and "csv"):
// per coordinate, degree-7 polynomial pieces on [t_i, t_{i+1}] that pass through the points,
// start and end at rest (velocity, acceleration and jerk zero at t_0 and t_n) and are C⁶ at
// interior points. These 8n conditions on the 8n coefficients are the Euler-Lagrange conditions
// of min ∫ |snap|² dt (snap⁽⁴⁾ = 0 on each piece, d⁴..d⁶ continuous): the minimiser is the
// unique solution of one sparse linear system, solved with Eigen's SparseLU, not iterated.
// Past t_n the spline holds its last point (every derivative zero); before t_0 its first.

#include <array>
#include <string>
#include <vector>

#include "src/so3.hpp"

namespace ftstune {

/// Piece i as p_i(τ) = Σ_m c_{i,m} τ^m with τ = (t − t_i)/h_i ∈ [0, 1], h_i = t_{i+1} − t_i
/// (local, scaled time keeps the system well conditioned for any time unit).
class MinSnapSpline {
 public:
  /// The end conditions: `rest` (velocity, acceleration, jerk zero at t_0 and t_n: waypoints a
  /// vehicle stops at) or `natural` (derivatives 4, 5, 6 zero there: the free ends of the same
  /// minimisation, for samples of a path already in motion, e.g. a log or a Python callable).
  enum class Ends { rest, natural };
  static constexpr int kDegree = 7;
  static constexpr int kDerivatives = 4;  // values up to the 4th derivative (snap)

  MinSnapSpline() = default;
  /// Solves the system for `dims` coordinates at once: values[i] holds the dims numbers at
  /// times[i]. Throws std::invalid_argument on fewer than 2 points, times not strictly
  /// increasing or not finite, values not finite, or a singular system.
  MinSnapSpline(std::vector<double> times, const std::vector<std::vector<double>>& values, int dims,
                Ends ends = Ends::rest);

  int dims() const { return dims_; }
  const std::vector<double>& times() const { return times_; }
  long pieces() const { return static_cast<long>(times_.size()) - 1; }
  /// Coefficient m of piece i, coordinate d (local time τ).
  double coefficient(long i, int d, int m) const { return coef_[(i * dims_ + d) * 8 + m]; }

  /// d^k/dt^k of coordinate d at t, k = 0..kDerivatives: out[k].
  std::array<double, kDerivatives + 1> eval(double t, int d) const;
  /// The piece t falls in (−1 before t_0, pieces() at or past t_n).
  long piece_of(double t) const;

  bool operator==(const MinSnapSpline& o) const;

 private:
  std::vector<double> times_;
  std::vector<double> coef_;  // [piece][dim][8]
  std::vector<double> first_, last_;  // the points at t_0 and t_n, held outside [t_0, t_n]
  int dims_ = 0;
};

/// Times for `points` from their distances so that the min-snap spline's peak speed is
/// `max_speed`: durations proportional to the segment lengths, then all times scaled by one
/// factor (the min-snap spline scales exactly with uniform time scaling: p_α(t) = p(t/α)), the
/// peak found over 256 samples per piece. Throws std::invalid_argument for two consecutive
/// equal points or a non-positive max_speed.
std::vector<double> min_snap_times_for_speed(const std::vector<Vec3d>& points, double max_speed);

/// Unwraps angles (rad) so consecutive ones differ by at most π: a logged yaw that jumps from
/// π to −π turns through the short way.
std::vector<double> unwrap_angles(std::vector<double> yaw);

}  // namespace ftstune
