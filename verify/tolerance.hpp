#pragma once
// Disturbance tolerance of the discrete attitude loop, Corollary 6.1.
//   N = {(Q, ω) : |s_K(Q)| ≤ s_max, |ψ| ≤ Ψ_max < 1}                                (81)
//   |uD_k| ≤ k_l Δt (Ψ_max^{2/p} + s_max^{2/p}) / Ψ_max  ⇒  (Q, ω) → N in finite time  (82)
// The bound is computed exactly as printed (a torque impulse; divided by Δt it is the
// equivalent torque bound), beside the other readings of the proof ((87)-(88) with 1/p, and
// the J-weighted ψ), and then tested on every (Δt, T) of the study: the largest disturbance
// torque δ for which the closed loop, from every one of a seeded set of initial conditions,
// converges into N around I (Q in the component of N that contains I; docs/verification.md)
// and stays there over a scored window, found by bisection on δ per disturbance (constant in
// each of 26 directions, bounded random per seed, sinusoidal per frequency and axis); each
// class reports its smallest tolerance (its worst case). The monotonicity bisection assumes
// is checked by re-running a few magnitudes below the one found. Beside it, the steady-state
// prediction: a constant torque τ_D makes ψ_{k+1} = Φ(ψ_k)ψ_k + ΔtJ⁻¹τ_D settle at the fixed
// point (1 − Φ(ψ*))ψ* = ΔtJ⁻¹τ_D, so the tolerated torque is the one whose ψ* reaches the edge
// of N. Runs are parallel (threads or MPI ranks); results do not depend on their number.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "src/problem.hpp"

namespace ftstune::exec {
class Executor;
}

namespace ftstune {

struct ToleranceBound {
  double bound_impulse = 0;  // (82), N m s
  double bound_torque = 0;   // (82) / Δt, N m
};

/// Throws InputError unless 0 < psi_max < 1 and s_max > 0 (and kl, dt, p valid).
ToleranceBound tolerance_bound(double kl, double dt, double p, double s_max, double psi_max);

/// The readings of (82) as torques (N m; each is independent of Δt):
///   printed:     k_l (Ψ_max^{2/p} + s_max^{2/p}) / Ψ_max                      (82)
///   exponent_1p: k_l (Ψ_max^{1/p} + s_max^{1/p}) / Ψ_max                      (87)-(88)
///   J_weighted:  k_l ((λ_min(J) Ψ_max²)^{1/p} + s_max^{2/p}) / Ψ_max           (87) with ψᵀJψ
struct ToleranceReadings {
  double printed = 0, exponent_1p = 0, J_weighted = 0;
};
ToleranceReadings tolerance_readings(const Problem& pb, double s_max, double psi_max);

/// The steady-state prediction for a constant torque along the unit vector d (docs/verification.md):
/// ψ_lim = min(k_l s_max^{2/p − 1}, Ψ_max) (ψ* = k_l z_K(Q*) at rest, |z_K| = |s_K|^{2/p − 1}),
/// τ(d) = 2Γ ψ_lim / (Δt |J⁻¹d| ((ψ_lim² ĵᵀJĵ)^q + Γ)),  ĵ = J⁻¹d/|J⁻¹d|.
double steady_state_torque(const Problem& pb, double s_max, double psi_max, const Vec3d& d);

/// Whether N is a neighbourhood of (I, 0) inside S × R³ (58) for this K: along rays
/// Q = exp(θ n^) from I (n on a Fibonacci sphere), the ray must leave {|s_K| ≤ s_max}
/// before θ = π (else the sublevel set reaches another critical point of Remark 5.1) and
/// must stay in S until it does. max_exit_angle: the largest angle at which a ray leaves,
/// the radius of the component of N around I.
struct NeighbourhoodCheck {
  int directions = 0;
  int exits_before_pi = 0;    // rays that leave {|s_K| ≤ s_max} before θ = π
  int stay_in_S = 0;          // rays inside S (58) until they leave {|s_K| ≤ s_max}
  double max_exit_angle = 0;  // rad
  bool well_defined() const { return exits_before_pi == directions; }
  bool inside_S() const { return stay_in_S == directions; }
};
NeighbourhoodCheck check_neighbourhood(const Vec3d& K, double s_max, int directions = 400);

/// Q ∈ S of (58): Q_ii ≥ 0 and Q_ij Q_ji ≤ 0 (i ≠ j).
bool in_S(const Mat3d& Q);

/// N around I: (Q, ψ) in N (81) and Q in the component of {|s_K| ≤ s_max} that contains I
/// (attitude error angle ≤ theta_max, and the diagonal of S, Q_ii ≥ 0, which every other
/// critical point of Remark 5.1 breaks). The product conditions of S are not required: near
/// I they fail, at fourth order in θ, for rotation axes near a coordinate plane
/// (docs/verification.md), so no disturbed steady state could be asked to meet them.
struct NeighbourhoodN {
  double s_max = 0.1, psi_max = 0.5, theta_max = 0;
  bool strict_S = false;  // also require S's product conditions Q_ij Q_ji ≤ 0
};
bool in_N_around_identity(const Mat3d& Q, const Vec3d& psi, const Vec3d& K, const NeighbourhoodN& n);
/// N around I for the problem's K: theta_max from check_neighbourhood.
NeighbourhoodN neighbourhood_of_identity(const Vec3d& K, double s_max, double psi_max);

struct ToleranceClass {
  std::string name;             // constant | random | sinusoidal
  double empirical_torque = 0;  // smallest tolerated |τ_D| over the class's disturbances (N m)
  std::string worst;            // which disturbance gave it
  int cases = 0;
  int skipped = 0;              // sinusoids at or above the Nyquist frequency 1/(2Δt) (not run)
  int non_monotone = 0;         // cases where a magnitude below the bisection's failed
  int unbounded = 0;            // cases that never failed up to the bracket's end (a lower bound)
};

struct ToleranceSettings {
  double s_max = 0.1, psi_max = 0.5;
  int random_runs = 16;
  std::uint64_t seed = 1;
  std::vector<double> frequencies = {0.1, 0.5, 1.0, 2.0, 5.0};  // Hz
  int iterations = 20;    // bisection steps
  int threads = 1;
  double enter_by = 0.8;  // the errors must be in N from this fraction of T on
  int initial_conditions = 4;   // the problem's own and 3 seeded perturbations of (R0, Ω0)
  double ic_rotation = 0.5;     // rad: the perturbations' rotation angle, uniform in [0, this]
  double ic_omega = 0.5;        // rad/s: their angular velocity, uniform in the ball
  std::vector<double> scan = {0.75, 0.5, 0.25, 0.1};  // fractions of δ re-checked below it
  bool strict_S = false;  // N around I also requires S's product conditions (see NeighbourhoodN)
};

/// The tolerance on one (Δt, T).
struct ToleranceGrid {
  TimeGrid grid;
  ToleranceBound bound;          // (82) as printed
  ToleranceReadings readings;    // (82) and its other readings, as torques
  double steady_state_torque = 0;  // the prediction for the constant class (its worst direction)
  std::string steady_state_worst;
  bool undisturbed_enters = false;  // from every initial condition (else every tolerance is 0)
  std::vector<ToleranceClass> classes;
  double ratio = 0;   // min over the classes of empirical / bound (printed)
  bool holds = false;  // ratio ≥ 1: no disturbance below the bound kept the errors out of N
};

struct ToleranceResult {
  ToleranceBound bound;
  NeighbourhoodCheck neighbourhood;
  NeighbourhoodN N;
  bool undisturbed_enters = false;
  std::vector<ToleranceClass> classes;  // on the problem's own (Δt, T)
  std::vector<ToleranceGrid> per_dt;    // every (Δt, T) of the study (measure_tolerance_study)
};

/// The initial conditions a disturbance must be tolerated from: the problem's own first, then
/// count − 1 perturbations R0 exp(θ n^), Ω0 + w (n uniform on the sphere, θ uniform in
/// [0, rotation], w uniform in the ball of radius omega), each from (seed, index) alone.
std::vector<Problem> tolerance_initial_conditions(const Problem& pb, const ToleranceSettings& s);

/// The horizon of a sinusoid of `frequency` Hz on (dt, tf): the scored window [enter_by·tf, horizon]
/// covers at least one period, max(tf, enter_by·tf + max((1 − enter_by)·tf, 1/frequency)) in whole steps.
double tolerance_case_horizon(double tf, double dt, double enter_by, double frequency);

/// True when, from t = enter_by·T to the end of the run, the discrete scheme's errors stay in
/// N around I (and the rollout completes).
bool enters_neighbourhood(const Problem& pb, const NeighbourhoodN& n, double enter_by);

/// The largest δ with pass(δ), by bracketing from `start` (×4 up to 12 times) then bisection,
/// re-checked at scan·δ: a failure there makes the result the largest scanned magnitude below
/// every failing one (0 if none passes), and `monotone` false. `unbounded`: no failure found up
/// to start·4^11 (the value is then a lower bound).
struct BisectionResult {
  double value = 0;
  bool monotone = true, unbounded = false;
};
template <class Pass>
BisectionResult bisect_tolerance(Pass pass, double start, int iterations, const std::vector<double>& scan);

/// The tolerance on the problem's own (Δt, T), on s.threads threads.
ToleranceResult measure_tolerance(const Problem& pb, const ToleranceSettings& s);
/// The same, and per_dt on every (Δt, T) of pb.scenario.study.
ToleranceResult measure_tolerance_study(const Problem& pb, const ToleranceSettings& s);
/// The same on `executor`'s threads or MPI ranks (s.threads unused): every bisection of every
/// (Δt, T) is one task of exec::map_tasks (collective under MPI; every process gets the
/// result, identical for any thread or rank count). Throws Interrupted, exec::RankLost.
ToleranceResult measure_tolerance(const Problem& pb, const ToleranceSettings& s, exec::Executor& executor);
ToleranceResult measure_tolerance_study(const Problem& pb, const ToleranceSettings& s, exec::Executor& executor);

// ---------------------------------------------------------------------------

template <class Pass>
BisectionResult bisect_tolerance(Pass pass, double start, int iterations, const std::vector<double>& scan) {
  BisectionResult r;
  double lo = 0, hi = start;
  int expand = 0;
  while (expand < 12 && pass(hi)) lo = hi, hi *= 4, ++expand;
  if (expand == 12) {  // every magnitude tried passed: lo is a lower bound of the tolerance
    r.value = lo;
    r.unbounded = true;
    return r;
  }
  for (int i = 0; i < iterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    (pass(mid) ? lo : hi) = mid;
  }
  // the scan: pass at scan·lo, each a magnitude below the one found
  std::vector<std::pair<double, bool>> probes;
  for (double f : scan)
    if (f > 0 && f < 1 && lo > 0) probes.emplace_back(f * lo, pass(f * lo));
  double smallest_fail = HUGE_VAL;
  for (const auto& [delta, ok] : probes)
    if (!ok) r.monotone = false, smallest_fail = std::min(smallest_fail, delta);
  r.value = r.monotone ? lo : 0.0;
  if (!r.monotone)
    for (const auto& [delta, ok] : probes)
      if (ok && delta < smallest_fail) r.value = std::max(r.value, delta);
  return r;
}

}  // namespace ftstune
