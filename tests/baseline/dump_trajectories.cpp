// Dumps the double rollouts of a fixed set of cases, to compare the core before and after a
// change of its arithmetic. Uses only the oldest rollout API (rollout(pb, scheme, ws, reuse),
// ws.rows), so the same file builds against older versions of src/ and against today's.
//
//   dump_trajectories full FILE     every row of every case, raw doubles (for compare_trajectories.py)
//   dump_trajectories sampled FILE  every 50th row and the last, as hex floats (tests/baseline/*.txt)
//
// A row contributes b, v, R, Ω (18 values), f, τ (4) and V_pos, V_l, V_psi, V_morse, V_ct,
// att_err (6): 28 values.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "src/rollout.hpp"

using namespace ftstune;

namespace {

struct Case {
  std::string name;
  Problem pb;
  Scheme scheme;
  bool reuse = true;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  for (Scheme s : {Scheme::discrete, Scheme::continuous}) {
    const std::string sn = to_string(s);
    Problem pb;
    out.push_back({sn + "/paper", pb, s});
    for (double kl : {0.5, 1.0}) {
      Problem p = pb;
      p.discrete.kl = kl;
      out.push_back({sn + "/kl=" + std::to_string(kl).substr(0, 3), p, s});
    }
    pb.discrete.kl = 0.5;
    out.push_back({sn + "/kl=0.5/no-reuse", pb, s, false});
    Problem lag = pb;
    lag.options.desired_attitude = DesiredAttitudeMode::lagged;
    lag.options.desired_rates = DesiredRates::backward;
    lag.options.continuous_torque = ContinuousTorque::literal;
    out.push_back({sn + "/lagged-backward-literal", lag, s});
    Problem proj = pb;
    proj.options.thrust = ThrustMode::projection;
    out.push_back({sn + "/projection", proj, s});
    Problem fa = pb;
    fa.options.coupling = Coupling::fully_actuated;
    out.push_back({sn + "/fully-actuated", fa, s});
    Problem dist = pb;
    dist.disturbance.force.kind = DisturbanceKind::sinusoidal;
    dist.disturbance.force.vector = Vec3d(0.5, -0.2, 0.1);
    dist.disturbance.force.omega = 3.0;
    dist.disturbance.torque.kind = DisturbanceKind::random;
    dist.disturbance.torque.bound = 0.05;
    dist.disturbance.torque.seed = 7;
    out.push_back({sn + "/disturbed", dist, s});
    Problem veh = pb;
    veh.vehicle.m = 4.3;
    veh.vehicle.actuators.thrust_max = 60.0;
    veh.vehicle.actuators.torque_max = Vec3d(0.5, 0.5, 0.3);
    veh.vehicle.actuators.motor_tau = 0.02;
    veh.vehicle.actuators.delay_steps = 1;
    veh.sensor.position = 1e-3;
    veh.sensor.attitude = 1e-3;
    veh.sensor.angular_velocity = 1e-3;
    veh.sensor.seed = 3;
    out.push_back({sn + "/vehicle-actuators-sensor", veh, s});
    Problem hover;
    hover.scenario.reference.kind = TrajectoryKind::hover;
    hover.scenario.reference.point = Vec3d(0.5, -1.0, -2.0);
    hover.scenario.b0 = Vec3d(1.0, -0.5, -2.5);
    out.push_back({sn + "/hover-offset", hover, s});
    for (double dt : {0.05, 0.1}) {
      Problem st = pb;
      st.scenario.dt = dt;
      st.scenario.tf = 500 * dt;
      out.push_back({sn + "/dt=" + std::to_string(dt).substr(0, 4), st, s});
    }
  }
  return out;
}

void row_values(const StepRecord<double>& r, double* v) {
  int n = 0;
  for (int i = 0; i < 3; ++i) v[n++] = r.b(i);
  for (int i = 0; i < 3; ++i) v[n++] = r.v(i);
  for (int i = 0; i < 9; ++i) v[n++] = r.R(i);
  for (int i = 0; i < 3; ++i) v[n++] = r.Omega(i);
  v[n++] = r.f;
  for (int i = 0; i < 3; ++i) v[n++] = r.tau(i);
  v[n++] = r.V_pos;
  v[n++] = r.V_l;
  v[n++] = r.V_psi;
  v[n++] = r.V_morse;
  v[n++] = r.V_ct;
  v[n++] = r.att_err;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || (std::strcmp(argv[1], "full") != 0 && std::strcmp(argv[1], "sampled") != 0)) {
    std::fprintf(stderr, "usage: %s full|sampled FILE\n", argv[0]);
    return 2;
  }
  const bool full = std::strcmp(argv[1], "full") == 0;
  std::FILE* out = std::fopen(argv[2], full ? "wb" : "w");
  if (!out) return 2;
  if (!full) std::fprintf(out, "# case rows status; then: k and 28 values (b v R Omega f tau V_pos V_l V_psi V_morse V_ct att_err)\n");
  for (const Case& c : cases()) {
    RolloutWorkspace<double> ws;
    ws.prepare(c.pb);
    const RolloutResult res = rollout(c.pb, c.scheme, ws, c.reuse);
    double v[28];
    if (full) {
      const long n = static_cast<long>(c.name.size());
      std::fwrite(&n, sizeof n, 1, out);
      std::fwrite(c.name.data(), 1, c.name.size(), out);
      std::fwrite(&res.rows, sizeof res.rows, 1, out);
      for (long k = 0; k < res.rows; ++k) {
        row_values(ws.rows[k], v);
        std::fwrite(v, sizeof(double), 28, out);
      }
    } else {
      std::fprintf(out, "case %s %ld %s\n", c.name.c_str(), res.rows, to_string(res.status));
      for (long k = 0; k < res.rows; ++k) {
        if (k % 50 != 0 && k != res.rows - 1) continue;
        row_values(ws.rows[k], v);
        std::fprintf(out, "%ld", k);
        for (double x : v) std::fprintf(out, " %a", x);
        std::fprintf(out, "\n");
      }
    }
    std::printf("%-36s %-9s rows %ld\n", c.name.c_str(), to_string(res.status), res.rows);
  }
  std::fclose(out);
  return 0;
}
