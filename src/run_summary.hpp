#pragma once
// The figures of one rollout that every command reports: ΔV_max of eq (97) in total and
// per component with its rounding threshold, final errors, input extremes, settling time.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "src/numeric.hpp"
#include "src/problem.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// An increment V_{k+1} − V_k is "significant" when it exceeds
/// kRoundingFactor·ε·max(|V_k|, |V_{k+1}|): V is a sum of a dozen rounded products of
/// state components that are themselves rounded, so a difference of two such sums carries
/// an error of a few tens of ε·|V|.
inline constexpr double kRoundingFactor = 64.0;
inline bool significant_increment(double V0, double V1) {
  return V1 - V0 > kRoundingFactor * kEps * std::max(std::fabs(V0), std::fabs(V1));
}

/// max over k of the positive values of V_{k+1} − V_k (eq 97): 0 when none is positive.
struct IncrementStats {
  double dV_max = 0.0;
  long argmax_step = -1;  // k of the largest positive increment, −1 when none
  long positive = 0;      // number of k with V_{k+1} − V_k > 0
  long significant = 0;   // positive increments above the rounding threshold
  double V_max = 0.0;     // max |V_k| over the run: the scale of the paper's "machine precision"

  /// The paper's sense of "negligible (to machine precision)": ΔV_max within rounding of
  /// the largest V of the run.
  bool rounding_level_of_run() const { return dV_max <= kRoundingFactor * kEps * V_max; }
};

/// Increments of the sequence V(0), ..., V(n−1).
template <class GetV>
IncrementStats increments(long n, GetV V) {
  IncrementStats s;
  for (long k = 0; k + 1 < n; ++k) {
    const double V0 = V(k), V1 = V(k + 1);
    s.V_max = std::max({s.V_max, std::fabs(V0), std::fabs(V1)});
    const double dV = V1 - V0;
    if (dV > 0) {
      ++s.positive;
      if (significant_increment(V0, V1)) ++s.significant;
      if (dV > s.dV_max) {
        s.dV_max = dV;
        s.argmax_step = k;
      }
    }
  }
  return s;
}
inline IncrementStats increments_of(const std::vector<double>& V) {
  return increments(static_cast<long>(V.size()), [&](long k) { return V[k]; });
}

/// The first index of the final stretch of 0..n−1 on which inside(k) holds: the step from
/// which a run stays settled. −1 when inside(n−1) is false.
template <class Inside>
long settled_from(long n, Inside inside) {
  long first = -1;
  for (long k = n - 1; k >= 0 && inside(k); --k) first = k;
  return first;
}

/// First step from which |b − b_d| stays below tol over rows 0..rows−1 (−1: never).
inline long position_settled_from(const RolloutWorkspace<double>& ws, long rows, double tol) {
  return settled_from(rows, [&](long k) { return (ws.rows[k].b - ws.rows[k].bd).norm() < tol; });
}

struct RunSummary {
  Scheme scheme = Scheme::discrete;
  Coupling coupling = Coupling::underactuated;
  double dt = 0, tf = 0;
  long steps = 0;
  RolloutResult result;
  double final_position_error = 0;  // |b − b_d(t)| at the last valid row (m)
  double final_attitude_error = 0;  // eq (96) at the last valid row (rad)
  double max_thrust = 0, min_thrust = 0;  // over the commanded inputs of the applied steps (N)
  double max_torque = 0;                  // max |τ| over them (N m)
  // what the vehicle applied (through its actuators' delay, saturation and lag): the same as
  // the commanded inputs when [vehicle] has no actuator limits
  double max_applied_thrust = 0, min_applied_thrust = 0;
  double max_applied_torque_component = 0;  // max |τ_i| (N m): saturation is per axis
  long clipped_steps = 0;                   // steps whose command saturation changed
  IncrementStats total;  // V = V_pos (35) + V_att (66)
  IncrementStats pos;    // V_pos (35)
  IncrementStats att;    // V_att (66)
  IncrementStats l;      // 𝒱_l (46)
  IncrementStats own;    // the scheme's own V: 𝒱_l + V_att (discrete), V_ct + V_att (continuous)
  std::optional<double> settling_time;  // first t after which |b̃| stays below settle_tol
  double settle_tol = 1e-3;
};

RunSummary summarize(const Problem& pb, Scheme scheme, const RolloutResult& res,
                     const RolloutWorkspace<double>& ws, double settle_tol = 1e-3);

}  // namespace ftstune
