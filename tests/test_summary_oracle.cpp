// The run summary's figures (src/run_summary.cpp) against an oracle: the same figures
// recomputed here from the rows by their definitions, in a few lines of test code that share
// nothing with summarize() but the rows. On runs where the extremes fall at step 0, at the
// last applied step and in between, complete and failed, with and without an actuator model.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "src/rollout.hpp"
#include "src/run_summary.hpp"

using namespace ftstune;

namespace {

/// The figures by their definitions (README "Run summary"; src/run_summary.hpp):
/// inputs over the applied steps (every row but the last of a complete run: the last row's
/// input is only commanded), errors at the last state, settling time the first t_k after which
/// |b − b_d| stays below tol to the end, ΔV_max the largest positive V_{k+1} − V_k.
struct Oracle {
  double max_thrust = -HUGE_VAL, min_thrust = HUGE_VAL, max_torque = 0;
  double max_applied_thrust = -HUGE_VAL, min_applied_thrust = HUGE_VAL, max_applied_torque_component = 0;
  long clipped = 0, applied = 0;
  long argmax_thrust = -1, argmax_torque = -1;
  double final_position_error = NAN, final_attitude_error = NAN;
  double settling_time = NAN;  // NaN: never settles (or the run failed)
  double dV_max = 0;
  long positive = 0;

  Oracle(const RolloutResult& res, const std::vector<StepRecord<double>>& rows, double tol) {
    applied = res.ok() ? res.rows - 1 : res.rows;
    for (long k = 0; k < applied; ++k) {
      const StepRecord<double>& r = rows[static_cast<size_t>(k)];
      if (r.f > max_thrust) max_thrust = r.f, argmax_thrust = k;
      min_thrust = std::min(min_thrust, r.f);
      const double tau = std::sqrt(r.tau(0) * r.tau(0) + r.tau(1) * r.tau(1) + r.tau(2) * r.tau(2));
      if (tau > max_torque) max_torque = tau, argmax_torque = k;
      max_applied_thrust = std::max(max_applied_thrust, r.f_applied);
      min_applied_thrust = std::min(min_applied_thrust, r.f_applied);
      for (int i = 0; i < 3; ++i) max_applied_torque_component = std::max(max_applied_torque_component, std::fabs(r.tau_applied(i)));
      clipped += r.clipped ? 1 : 0;
    }
    const long last_state = std::max(res.rows, res.state_rows) - 1;
    if (last_state >= 0) {
      const StepRecord<double>& r = rows[static_cast<size_t>(last_state)];
      const Vec3d e = r.b - r.bd;
      final_position_error = std::sqrt(e(0) * e(0) + e(1) * e(1) + e(2) * e(2));
    }
    if (res.rows > 0) final_attitude_error = rows[static_cast<size_t>(res.rows - 1)].att_err;
    // settling: scan forward, remembering the start of the current inside stretch
    if (res.ok()) {
      long start = -1;
      for (long k = 0; k < res.rows; ++k) {
        const Vec3d e = rows[static_cast<size_t>(k)].b - rows[static_cast<size_t>(k)].bd;
        const bool inside = std::sqrt(e.dot(e)) < tol;
        if (inside && start < 0) start = k;
        if (!inside) start = -1;
      }
      if (start >= 0) settling_time = rows[static_cast<size_t>(start)].t;
    }
    for (long k = 0; k + 1 < res.rows; ++k) {
      const StepRecord<double>& a = rows[static_cast<size_t>(k)];
      const StepRecord<double>& b = rows[static_cast<size_t>(k + 1)];
      const double Va = a.V_pos + a.V_psi + a.V_morse, Vb = b.V_pos + b.V_psi + b.V_morse;  // (97) = (35) + (66)
      if (Vb - Va > 0) {
        ++positive;
        dV_max = std::max(dV_max, Vb - Va);
      }
    }
  }
};

struct Case {
  std::string name;
  Problem pb;
  Scheme scheme = Scheme::discrete;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  out.push_back({"paper helix", Problem{}, Scheme::discrete});
  out.push_back({"continuous scheme", Problem{}, Scheme::continuous});
  Case kicked{"far from the reference at t = 0 (inputs largest at step 0)", Problem{}, Scheme::discrete};
  kicked.pb.discrete.kl = 0.5;
  kicked.pb.scenario.b0 = Vec3d(2.5, -1.0, 0.5);
  kicked.pb.scenario.Omega0 = Vec3d(1.5, -1.0, 0.8);
  out.push_back(kicked);
  Case diverging{"leaving the bounds (inputs largest at the last applied step)", Problem{}, Scheme::discrete};
  diverging.pb.scenario.dt = 0.1;
  diverging.pb.scenario.tf = 50;
  diverging.pb.options.max_position_error = 50;
  out.push_back(diverging);
  Case actuated{"saturation, lag and delay", Problem{}, Scheme::discrete};
  actuated.pb.discrete.kl = 0.5;
  actuated.pb.vehicle.actuators.thrust_max = 12.0;
  actuated.pb.vehicle.actuators.torque_max = Vec3d(0.3, 0.3, 0.2);
  actuated.pb.vehicle.actuators.motor_tau = 0.02;
  actuated.pb.vehicle.actuators.delay_steps = 1;
  out.push_back(actuated);
  Case settled{"settles (kl = 0.5)", Problem{}, Scheme::discrete};
  settled.pb.discrete.kl = 0.5;
  out.push_back(settled);
  Case at_rest{"hovering 1 mm off the point (inside the tolerance from step 0)", Problem{}, Scheme::discrete};
  at_rest.pb.scenario.reference.kind = TrajectoryKind::hover;
  at_rest.pb.scenario.reference.point = Vec3d(0, 0, 1);
  at_rest.pb.scenario.b0 = Vec3d(0.001, 0, 1);
  at_rest.pb.scenario.tf = 1;
  out.push_back(at_rest);
  return out;
}

}  // namespace

TEST_CASE("the run summary's figures equal an oracle computed from the rows by their definitions", "[summary]") {
  bool extreme_at_0 = false, extreme_at_last = false, extreme_inside = false, some_clipped = false, some_failed = false,
       some_settled = false, settled_at_0 = false;
  for (const Case& c : cases()) {
    INFO(c.name);
    RolloutWorkspace<double> ws;
    ws.prepare(c.pb);
    const RolloutResult res = rollout(c.pb, c.scheme, ws);
    REQUIRE(res.rows > 2);
    const double tol = 2e-3;
    const RunSummary s = summarize(c.pb, c.scheme, res, ws, tol);
    const Oracle o(res, ws.rows, tol);
    CHECK(s.max_thrust == o.max_thrust);
    CHECK(s.min_thrust == o.min_thrust);
    CHECK(s.max_torque == Approx(o.max_torque).epsilon(1e-15));  // |τ| by its own sum of squares
    CHECK(s.max_applied_thrust == o.max_applied_thrust);
    CHECK(s.min_applied_thrust == o.min_applied_thrust);
    CHECK(s.max_applied_torque_component == o.max_applied_torque_component);
    CHECK(s.clipped_steps == o.clipped);
    CHECK(s.final_position_error == Approx(o.final_position_error).epsilon(1e-15));
    CHECK((s.final_attitude_error == o.final_attitude_error ||
           (std::isnan(s.final_attitude_error) && std::isnan(o.final_attitude_error))));
    CHECK(s.total.dV_max == Approx(o.dV_max).epsilon(1e-14).margin(1e-300));
    CHECK(s.total.positive == o.positive);
    if (std::isnan(o.settling_time)) {
      CHECK(!s.settling_time);
    } else {
      REQUIRE(s.settling_time);
      CHECK(*s.settling_time == o.settling_time);
    }
    const long last_applied = o.applied - 1;
    extreme_at_0 = extreme_at_0 || o.argmax_thrust == 0 || o.argmax_torque == 0;
    extreme_at_last = extreme_at_last || o.argmax_thrust == last_applied || o.argmax_torque == last_applied;
    extreme_inside = extreme_inside || (o.argmax_torque > 0 && o.argmax_torque < last_applied);
    some_clipped = some_clipped || o.clipped > 0;
    some_failed = some_failed || !res.ok();
    some_settled = some_settled || !std::isnan(o.settling_time);
    settled_at_0 = settled_at_0 || o.settling_time == ws.rows[0].t;
  }
  // the cases cover what the figures can get wrong: an extreme at either end and inside, a
  // failed run (its last row is a state row), saturation, a settling time inside the run and
  // one at t_0 (settled from the first row on)
  CHECK(extreme_at_0);
  CHECK(extreme_at_last);
  CHECK(extreme_inside);
  CHECK(some_clipped);
  CHECK(some_failed);
  CHECK(some_settled);
  CHECK(settled_at_0);
}
