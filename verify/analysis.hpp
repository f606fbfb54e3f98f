#pragma once
// Verification of one rollout: Lyapunov increments per component, the empirical decrease
// rate of Lemma 3.1 (V_{k+1} − V_k ≤ −γ_k V_k^α), convergence, and a one-line verdict.
// What it reports is what the rollout did: "the worst case found", never a proof.

#include <optional>
#include <string>
#include <vector>

#include "src/rollout.hpp"
#include "src/run_summary.hpp"

namespace ftstune {

/// The fitted decrease rate over the steps where V is above rounding and decreasing:
/// α = slope of log(−ΔV_k) against log V_k (least squares), γ_min = min_k −ΔV_k / V_k^α.
struct DecreaseRate {
  bool available = false;  // fewer than 3 usable steps
  double alpha = 0, gamma_min = 0;
  long steps_used = 0;
};
DecreaseRate decrease_rate(const std::vector<double>& V);

struct ComponentAnalysis {
  std::string name;        // V, V_pos, V_l, V_att, V_psi, V_morse, V_own
  IncrementStats inc;
  DecreaseRate rate;
  double worst_relative = 0;  // largest significant ΔV_k / |V_k|
};

struct ConvergenceAnalysis {
  std::optional<long> settle_step_position;  // first k after which |b̃| stays < tol_position
  std::optional<long> settle_step_attitude;  // first k after which Φ_att stays < tol_attitude
  double final_position_error = 0, final_attitude_error = 0;
  double tail_decay = 0;   // |b̃| + Φ over the last 10% of the run: final / start of the tail
  bool stalled = false;    // above tolerance at T and the tail shrank by less than 2x
};

/// One rollout verified: its Lyapunov increments per component, decrease rates,
/// convergence and a verdict.
struct RunVerification {
  Scheme scheme = Scheme::discrete;
  std::string plant = "lgvi";
  Coupling coupling = Coupling::underactuated;
  double dt = 0, tf = 0;
  RolloutResult result;
  std::vector<ComponentAnalysis> components;  // [0] is V of eq (97)
  ConvergenceAnalysis convergence;
  std::string verdict;
};

/// The largest differences between two rollouts of the same problem over the rows both
/// reached (the discretisation gap): position (m), attitude |log(R_aᵀR_b)| (rad), Ω (rad/s).
struct TrajectoryDifference {
  double position = 0, attitude = 0, angular_velocity = 0;
  long rows = 0;
};
TrajectoryDifference compare_trajectories(const RolloutWorkspace<double>& a, long rows_a,
                                          const RolloutWorkspace<double>& b, long rows_b);

RunVerification analyze_run(const Problem& pb, Scheme scheme, const std::string& plant, const RolloutResult& res,
                      const RolloutWorkspace<double>& ws, double tol_position = 1e-3, double tol_attitude = 1e-3);

}  // namespace ftstune
