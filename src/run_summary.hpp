#pragma once
// The figures of one rollout that every command reports: ΔV_max of eq (97) in total and
// per component against its noise floor, final errors, input extremes, settling time.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "src/closed_loop.hpp"
#include "src/noise_floor.hpp"
#include "src/numeric.hpp"
#include "src/problem.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// An increment V_{k+1} − V_k is significant when it exceeds the noise floors of both ends,
/// ν_k + ν_{k+1}: the precision to which the rollout's V can be computed at those steps, from
/// the rounding of the quantities it is computed from (src/noise_floor.hpp,
/// docs/verification.md). Below it the increment is indistinguishable from rounding.
inline bool significant_increment(double V0, double V1, double floor0, double floor1) {
  return V1 - V0 > floor0 + floor1;
}

/// How the states of a run were produced, for the rounding they carry: by the LGVI update (15)
/// from the previous row (rounded as lgvi_update_rounding says), or integrated by CVODE and
/// only represented in double (its integration error is the gap being measured, not rounding).
enum class StateSource { lgvi, integrated };

/// The rounding the state of each row 0..rows−1 carries from the update that produced it:
/// the plant's update and the law's output at the row before, recomputed from the two rows
/// (row 0, the initial state, is given exactly).
std::vector<StateRounding> state_rounding(const ClosedLoopModel<double>& model, const RolloutWorkspace<double>& ws,
                                          long rows, StateSource source);

/// The noise floor of every Lyapunov part at rows 0..rows−1 of a double rollout of `model`
/// (src/noise_floor.hpp, docs/verification.md), recomputed from each row, the reference and the
/// model's gains (the same operations the law performed) and state_rounding(). Nothing of it
/// runs inside the rollout: analyses call it afterwards.
std::vector<LyapunovFloor> noise_floors(const ClosedLoopModel<double>& model, const RolloutWorkspace<double>& ws,
                                        long rows, StateSource source = StateSource::lgvi);

/// Floors of the sums: each part's floor plus the rounding of the sum.
inline double floor_V_att(const StepRecord<double>& r, const LyapunovFloor& f) {
  return f.psi + f.morse + kUnitRoundoff * std::fabs(r.V_att());
}
inline double floor_V(const StepRecord<double>& r, const LyapunovFloor& f) {
  return f.pos + f.psi + f.morse + 2 * kUnitRoundoff * std::fabs(r.V());
}
inline double floor_V_own(const StepRecord<double>& r, const LyapunovFloor& f, Scheme s) {
  return (s == Scheme::discrete ? f.l : f.ct) + f.psi + f.morse + 2 * kUnitRoundoff * std::fabs(r.V_own(s));
}

/// The paper's reading of "negligible (to machine precision)": ΔV_max within
/// kRoundingFactor·ε of the run's largest V (a scale for the whole run, not per step).
inline constexpr double kRoundingFactor = 64.0;

/// max over k of the positive values of V_{k+1} − V_k (eq 97): 0 when none is positive.
struct IncrementStats {
  double dV_max = 0.0;
  long argmax_step = -1;  // k of the largest positive increment, −1 when none
  long positive = 0;      // number of k with V_{k+1} − V_k > 0
  long significant = 0;   // positive increments above their noise floor ν_k + ν_{k+1}
  double V_max = 0.0;     // max |V_k| over the run: the scale of the paper's "machine precision"
  double noise_floor_max = 0.0;    // the largest threshold ν_k + ν_{k+1} used
  double floor_at_argmax = 0.0;    // the threshold at the largest increment
  double dV_max_significant = 0.0;   // the largest significant increment (0: none)
  long argmax_significant_step = -1;
  /// Steps k whose V_k, V_{k+1} or threshold is not finite (an overflow in V or its floor):
  /// their increment cannot be judged, and no verdict of the run can be read (undetermined).
  long undetermined = 0;
  long first_undetermined_step = -1;

  bool determined() const { return undetermined == 0; }
  /// "V or its noise floor is not finite at 3 steps (first: k = 12), so no verdict can be read".
  std::string why_undetermined() const {
    return "V or its noise floor is not finite at " + std::to_string(undetermined) + " steps (first: k = " +
           std::to_string(first_undetermined_step) + "), so no verdict can be read";
  }
  /// The paper's sense of "negligible (to machine precision)": ΔV_max within rounding of
  /// the largest V of the run (meaningful only when determined()).
  bool rounding_level_of_run() const { return determined() && dV_max <= kRoundingFactor * kEps * V_max; }
};

/// Increments of the sequence V(0), ..., V(n−1) against the noise floors floor(0), ..., floor(n−1).
template <class GetV, class GetFloor>
IncrementStats increments(long n, GetV V, GetFloor floor) {
  IncrementStats s;
  for (long k = 0; k + 1 < n; ++k) {
    const double V0 = V(k), V1 = V(k + 1);
    const double threshold = floor(k) + floor(k + 1);
    if (!std::isfinite(V0) || !std::isfinite(V1) || !std::isfinite(threshold) || !std::isfinite(V1 - V0)) {
      if (s.undetermined++ == 0) s.first_undetermined_step = k;  // never judged against an infinite floor
      continue;
    }
    s.V_max = std::max({s.V_max, std::fabs(V0), std::fabs(V1)});
    s.noise_floor_max = std::max(s.noise_floor_max, threshold);
    const double dV = V1 - V0;
    if (dV > 0) {
      ++s.positive;
      if (dV > threshold) {
        ++s.significant;
        if (dV > s.dV_max_significant) {
          s.dV_max_significant = dV;
          s.argmax_significant_step = k;
        }
      }
      if (dV > s.dV_max) {
        s.dV_max = dV;
        s.argmax_step = k;
        s.floor_at_argmax = threshold;
      }
    }
  }
  return s;
}
inline IncrementStats increments_of(const std::vector<double>& V, const std::vector<double>& floor) {
  return increments(static_cast<long>(V.size()), [&](long k) { return V[k]; }, [&](long k) { return floor[k]; });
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
  // tracking over the valid rows: |b − b_d| and the heading error, the angle from the body's
  // R e1 to b1c's part normal to R e3 (b1c from trajectory.yaw, or options.heading): zero when
  // R = R_d, whatever the tilt
  double max_position_error = 0, rms_position_error = 0;  // m
  double heading_error_final = 0, heading_error_max = 0, heading_error_rms = 0;  // rad
  double rms_thrust = 0, rms_torque = 0;  // over the applied steps (N, N m)
  // how far the vehicle goes past the reference along its initial error u = b̃_0/|b̃_0|:
  // max_k max(0, −b̃_k·u) / |b̃_0| (0 when b̃_0 = 0), the vector form of a step's overshoot
  double overshoot = 0;
  std::optional<double> settling_time;  // first t after which |b̃| stays below settle_tol
  double settle_tol = 1e-3;
};

/// `source`: how the rows' states were produced (the CVODE plant: StateSource::integrated).
RunSummary summarize(const Problem& pb, Scheme scheme, const RolloutResult& res,
                     const RolloutWorkspace<double>& ws, double settle_tol = 1e-3,
                     StateSource source = StateSource::lgvi);

}  // namespace ftstune
