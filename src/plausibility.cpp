// Plausibility warnings (src/plausibility.hpp).
#include "src/plausibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/rollout.hpp"

namespace ftstune {

namespace {

/// 3 significant digits: a warning's numbers are for a reader, not a replay.
std::string g3(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

/// The first command of `scheme`: the state at t = 0 through one step of the rollout (the laws
/// as they run); nullopt when the law fails there (the run reports that itself).
std::optional<StepRecord<double>> first_command(const Problem& pb, Scheme scheme) {
  Problem one = pb.on_grid({pb.scenario.dt, pb.scenario.dt});
  one.scenario.study.clear();
  RolloutWorkspace<double> ws;
  ws.prepare(one);
  const RolloutResult res = rollout(one, scheme, ws);
  if (res.rows < 1) return std::nullopt;
  return ws.rows[0];
}

}  // namespace

std::vector<PlausibilityWarning> plausibility_warnings(const Problem& pb) {
  std::vector<PlausibilityWarning> out;
  const Plant vp = pb.vehicle_plant();
  // the inertia against the mass: a multirotor's radius of gyration sqrt(J_ii / m) is cm to m
  for (int i = 0; i < 3; ++i) {
    const double k = std::sqrt(pb.plant.J(i, i) / pb.plant.m);
    if (k < kMinGyrationRadius || k > kMaxGyrationRadius) {
      out.push_back({"plant.J", "the radius of gyration sqrt(J_" + std::string(1, "xyz"[i]) + std::string(1, "xyz"[i]) +
                                    " / m) = " + g3(k) + " m for m = " + g3(pb.plant.m) +
                                    " kg is outside " + g3(kMinGyrationRadius) + " .. " +
                                    g3(kMaxGyrationRadius) + " m (m in kg, J in kg m^2?)"});
      break;
    }
  }
  // hovering needs m g of thrust
  if (const auto& fmax = pb.vehicle.actuators.thrust_max)
    if (vp.m * vp.g > *fmax)
      out.push_back({"vehicle.thrust_max", "the hover thrust m g = " + g3(vp.m * vp.g) +
                                               " N is above the thrust limit " + g3(*fmax) + " N"});
  // the initial angular velocity
  const double w0 = pb.scenario.Omega0.norm();
  if (w0 > kMaxInitialRate)
    out.push_back({"scenario.Omega0", "|Omega0| = " + g3(w0) + " rad/s is over " +
                                          g3(kMaxInitialRate) + " rad/s (deg/s? the unit is rad/s)"});
  // the time step against the reference's speed
  const long steps = pb.steps();
  const long stride = std::max(1L, steps / 10000);
  double step_move = 0, accel = 0, turn = 0;
  for (long k = 0; k <= steps; k += stride) {
    const ReferenceSample a = pb.scenario.reference.at(k * pb.scenario.dt),
                          b = pb.scenario.reference.at((k + 1) * pb.scenario.dt);
    step_move = std::max(step_move, (b.b - a.b).norm());
    accel = std::max(accel, a.a.norm());
    turn = std::max(turn, std::abs(b.yaw - a.yaw));
  }
  const double dt = pb.scenario.dt;
  if (dt > kVerySlowStep)
    out.push_back({"scenario.dt", "dt = " + g3(dt) + " s: a rigid body's attitude loop runs at tens to "
                                                               "hundreds of Hz (ms? the unit is s)"});
  else if (dt > kSlowStep && (step_move > 0.05 || accel > 1.0 || turn > 0.05))
    out.push_back({"scenario.dt", "dt = " + g3(dt) + " s with a fast reference (in one step it moves up to " +
                                      g3(step_move) + " m" + (turn > 0 ? " and turns up to " + g3(turn) + " rad" : "") +
                                      "; |a_d| reaches " + g3(accel) + " m/s^2)"});
  // a reference no vehicle follows (an oscillating spline through uneven times, a unit slip)
  if (accel > 5 * 9.81) {
    const TrajectoryKind kind = pb.scenario.reference.kind;
    const std::string key = kind == TrajectoryKind::waypoints ? "trajectory.times"
                            : kind == TrajectoryKind::csv     ? "trajectory.file"
                                                              : "scenario.trajectory";
    out.push_back({key, "the reference's acceleration reaches " + g3(accel) + " m/s^2 (" + g3(accel / 9.81) +
                            " g)" + (pb.scenario.reference.spline() ? ": a spline through uneven times swings out" : "")});
  }
  // the discrete law (37) is singular at b~ = 0 with v~ != 0: a start exactly on a moving reference
  {
    const ReferenceSample r0 = pb.scenario.reference.at(0.0), r1 = pb.scenario.reference.at(dt);
    const Vec3d vd0 = (r1.b - r0.b) / dt;
    if ((pb.scenario.b0 - r0.b).norm() == 0.0 && (pb.scenario.v0 - vd0).norm() > 0.0)
      out.push_back({"scenario.b0", "b0 = b_d(0) while v0 differs from the reference's first step (b_d(dt) - b_d(0))/dt: "
                                    "the discrete law (37) is singular there (b~ = 0, v~ != 0); start off the reference"});
  }
  // what the laws command at t = 0
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    const auto r = first_command(pb, scheme);
    if (!r) continue;
    const std::string section = to_string(scheme);
    const double acc = r->f / vp.m, limit = kMaxInitialAcceleration * std::max(vp.g, 9.81);
    if (acc > limit)
      out.push_back({section, "the " + section + " law commands f = " + g3(r->f) + " N at t = 0, " +
                                  g3(acc / 9.81) + " g for m = " + g3(vp.m) +
                                  " kg (over " + g3(kMaxInitialAcceleration) +
                                  " g: check b0, v0, Omega0 and the gains' units)"});
    else if (const auto& fmax = pb.vehicle.actuators.thrust_max; fmax && r->f > *fmax)
      out.push_back({section, "the " + section + " law commands f = " + g3(r->f) +
                                  " N at t = 0, above vehicle.thrust_max = " + g3(*fmax) + " N"});
  }
  return out;
}

}  // namespace ftstune
