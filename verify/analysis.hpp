#pragma once
// Verification of one rollout: Lyapunov increments per component against their noise floors
// (src/noise_floor.hpp), Lemma 3.1 tested as stated (V_{k+1} − V_k ≤ −γ_k V_k^α with α fixed by
// the theory), the paper's claims one by one (Theorem 4.2, Theorem 5.3, Table 1), convergence,
// and a one-line verdict. What it reports is what the rollout did: "the worst case found",
// never a proof. docs/verification.md derives the floors and states each test.

#include <optional>
#include <string>
#include <vector>

#include "src/rollout.hpp"
#include "src/run_summary.hpp"

namespace ftstune {

/// How many violating steps a check lists (all are counted).
inline constexpr size_t kListedSteps = 10;

/// Lemma 3.1 as stated: V_{k+1} − V_k ≤ −γ_k V_k^α, 0 < α < 1, γ_k ≥ η > 0 while V_k ≥ ε.
/// α is the theory's for the function (alpha_source says which equation fixes it); γ_k =
/// −(V_{k+1} − V_k)/V_k^α over the steps whose increment is above the noise floor
/// (|V_{k+1} − V_k| > ν_k + ν_{k+1}: the sign of γ_k is then known). γ_min < 0 exactly when a
/// significant positive increment exists; `holds` needs none and γ_min > 0.
struct LemmaCheck {
  double alpha = 0;
  std::string alpha_source;
  bool available = false;      // at least one step with a determined increment and V_k > 0
  double gamma_min = 0;        // min_k γ_k over those steps
  long gamma_min_step = -1;
  long steps_used = 0;
  long violations = 0;         // significant positive increments (γ_k < 0)
  std::vector<long> violation_steps;  // the first kListedSteps of them
  bool holds = false;
};
LemmaCheck lemma_3_1(const std::vector<double>& V, const std::vector<double>& floor, double alpha,
                     std::string alpha_source);

/// A fitted decrease rate, shown beside the theory's: α = slope of log(−ΔV_k) against log V_k
/// (least squares) over the decreasing steps above the floor, γ_min = min_k −ΔV_k / V_k^α.
/// Lemma 3.1 needs 0 < α < 1; a fit outside is flagged, not used.
struct DecreaseRate {
  bool available = false;  // fewer than 3 usable steps
  double alpha = 0, gamma_min = 0;
  long steps_used = 0;
  bool alpha_in_unit_interval() const { return available && alpha > 0 && alpha < 1; }
};
DecreaseRate decrease_rate(const std::vector<double>& V, const std::vector<double>& floor);

struct ComponentAnalysis {
  std::string name;        // V, V_pos, V_l, V_att, V_psi, V_morse, V_own
  IncrementStats inc;      // significant: against the noise floor
  LemmaCheck lemma;        // Lemma 3.1 with the theory's α
  DecreaseRate fitted;     // the fitted α beside it
  double worst_relative = 0;  // largest significant ΔV_k / |V_k|
};

/// One claim of the paper on one run: Theorem 4.2 (𝒱_l decreases), Theorem 5.3 (V_att
/// decreases), Table 1 (ΔV_max of V at rounding for the discrete scheme, significant for the
/// sampled continuous one). `holds` is empty where the claim does not concern the run's law.
struct Claim {
  std::string claim, function, statement;
  std::optional<bool> holds;  // empty: does not apply, or undetermined
  bool undetermined = false;  // it applies, but was read from a non-finite V or noise floor
  std::string evidence;
};

struct ConvergenceAnalysis {
  std::optional<long> settle_step_position;  // first k after which |b̃| stays < tol_position
  std::optional<long> settle_step_attitude;  // first k after which Φ_att stays < tol_attitude
  double final_position_error = 0, final_attitude_error = 0;
  double tail_decay = 0;   // |b̃| + Φ over the last 10% of the run: final / start of the tail
  bool stalled = false;    // above tolerance at T and the tail shrank by less than 2x
};

/// One rollout verified: its Lyapunov increments per component, Lemma 3.1 per component,
/// the paper's claims, convergence and a verdict.
struct RunVerification {
  Scheme scheme = Scheme::discrete;
  std::string plant = "lgvi";
  Coupling coupling = Coupling::underactuated;
  double dt = 0, tf = 0;
  RolloutResult result;
  std::vector<ComponentAnalysis> components;  // [0] is V of eq (97)
  std::vector<Claim> claims;                  // Theorem 4.2, Theorem 5.3, Table 1
  ConvergenceAnalysis convergence;
  std::string verdict;

  const ComponentAnalysis& component(const std::string& name) const;  // throws std::out_of_range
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
