#pragma once
// Disturbance tolerance of the discrete attitude loop, Corollary 6.1.
//   N = {(Q, ω) : |s_K(Q)| ≤ s_max, |ψ| ≤ Ψ_max < 1}                                (81)
//   |uD_k| ≤ k_l Δt (Ψ_max^{2/p} + s_max^{2/p}) / Ψ_max  ⇒  (Q, ω) → N in finite time  (82)
// The bound is computed exactly as printed (a torque impulse; divided by Δt it is the
// equivalent torque bound) and then tested: the largest disturbance torque δ for which
// the closed loop's attitude errors enter N and stay there, found by bisection on δ per
// disturbance (constant in each of 26 directions, bounded random per seed, sinusoidal
// per frequency and axis); each class reports its smallest tolerance (its worst case).
// Bisection assumes "enters N" is monotone in δ over the bracket; the runs are parallel
// and their results do not depend on the number of threads.

#include <string>
#include <vector>

#include "src/problem.hpp"

namespace ftstune {

struct ToleranceBound {
  double bound_impulse = 0;  // (82), N m s
  double bound_torque = 0;   // (82) / Δt, N m
};

/// Throws std::invalid_argument unless 0 < psi_max < 1 and s_max > 0 (and kl, dt, p valid).
ToleranceBound tolerance_bound(double kl, double dt, double p, double s_max, double psi_max);

/// Whether N is a neighbourhood of (I, 0) inside S × R³ (58) for this K: along rays
/// Q = exp(θ n^) from I (n on a Fibonacci sphere), the ray must leave {|s_K| ≤ s_max}
/// before θ = π (else the sublevel set reaches another critical point of Remark 5.1) and
/// must stay in S until it does.
struct NeighbourhoodCheck {
  int directions = 0;
  int exits_before_pi = 0;    // rays that leave {|s_K| ≤ s_max} before θ = π
  int stay_in_S = 0;          // rays inside S (58) until they leave {|s_K| ≤ s_max}
  bool well_defined() const { return exits_before_pi == directions; }
  bool inside_S() const { return stay_in_S == directions; }
};
NeighbourhoodCheck check_neighbourhood(const Vec3d& K, double s_max, int directions = 400);

struct ToleranceClass {
  std::string name;           // constant | random | sinusoidal
  double empirical_torque = 0;  // smallest tolerated |τ_D| over the class's disturbances (N m)
  std::string worst;          // which disturbance gave it
  int cases = 0;
};

struct ToleranceSettings {
  double s_max = 0.1, psi_max = 0.5;
  int random_runs = 16;
  std::uint64_t seed = 1;
  std::vector<double> frequencies = {0.1, 0.5, 1.0, 2.0, 5.0};  // Hz
  int iterations = 24;   // bisection steps
  int threads = 1;
  double enter_by = 0.8;  // the errors must be in N from this fraction of the run on
};

struct ToleranceResult {
  ToleranceBound bound;
  NeighbourhoodCheck neighbourhood;
  bool undisturbed_enters = false;  // the undisturbed loop enters N (else every tolerance is 0)
  std::vector<ToleranceClass> classes;
};

/// True when, from step ⌈enter_by·N⌉ to N, |s_K(Q_k)| ≤ s_max and |ψ_k| ≤ Ψ_max (discrete scheme).
bool enters_neighbourhood(const Problem& pb, double s_max, double psi_max, double enter_by);

ToleranceResult measure_tolerance(const Problem& pb, const ToleranceSettings& s);

}  // namespace ftstune
