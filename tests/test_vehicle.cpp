// The vehicle that flies: the CVODE plant holds the thrust magnitude (the force turns with
// the body), a vehicle that differs from the model, saturation, the lag's exact step
// response, the delay line, and sensor noise; each off-by-default feature leaves the run
// bit for bit as without it.
#include <catch2/catch.hpp>
#include <cmath>

#include "src/cvode_plant.hpp"
#include "src/problem_io.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"

using namespace ftstune;

namespace {

bool same_rows(const RolloutWorkspace<double>& a, const RolloutWorkspace<double>& b, long rows) {
  for (long k = 0; k < rows; ++k) {
    const auto &x = a.rows[k], &y = b.rows[k];
    if (!((x.b.array() == y.b.array()).all() && (x.v.array() == y.v.array()).all() &&
          (x.R.array() == y.R.array()).all() && (x.Omega.array() == y.Omega.array()).all() && x.f == y.f &&
          (x.tau.array() == y.tau.array()).all() && x.V() == y.V()))
      return false;
  }
  return true;
}

Problem tracking_problem() {
  Problem pb;
  pb.discrete.kl = 1.0;  // tracks the helix (the paper's k_l = 0.01 does not)
  return pb;
}

struct Spin {
  double f, m, w;
  Mat3d R0;
};
void spinning_thrust(double, const RigidBodyState<double>& x, const void* ctx, Vec3d& force, Vec3d& torque) {
  const Spin* s = static_cast<const Spin*>(ctx);
  force = s->f * x.R.col(2);  // the thrust along the body's e3 as it turns
  torque.setZero();
}

/// One sample interval integrated independently (classical RK4, 2000 substeps) with the
/// thrust magnitude and body torque held: the force along the integrated R(t) e3.
RigidBodyState<double> rk4_held_thrust(const Plant& p, RigidBodyState<double> x, double f, const Vec3d& tau, double dt) {
  struct D {
    Vec3d db, dv, dOmega;
    Mat3d dR;
  };
  auto deriv = [&](const RigidBodyState<double>& s) {
    D d;
    d.db = s.v;
    d.dv = p.g * Vec3d::UnitZ() - f * s.R.col(2) / p.m;
    d.dR = s.R * hat(s.Omega);
    d.dOmega = p.J.inverse() * ((p.J * s.Omega).cross(s.Omega) + tau);
    return d;
  };
  auto add = [](const RigidBodyState<double>& s, const D& d, double h) {
    return RigidBodyState<double>{s.b + h * d.db, s.v + h * d.dv, s.R + h * d.dR, s.Omega + h * d.dOmega};
  };
  const int n = 2000;
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    const D k1 = deriv(x), k2 = deriv(add(x, k1, h / 2)), k3 = deriv(add(x, k2, h / 2)), k4 = deriv(add(x, k3, h));
    x.b += h / 6 * (k1.db + 2 * k2.db + 2 * k3.db + k4.db);
    x.v += h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    x.R += h / 6 * (k1.dR + 2 * k2.dR + 2 * k3.dR + k4.dR);
    x.Omega += h / 6 * (k1.dOmega + 2 * k2.dOmega + 2 * k3.dOmega + k4.dOmega);
  }
  return x;
}

}  // namespace

TEST_CASE("CVODE open loop: a thrust along R(t) e3 of a body spinning about a principal axis = the closed form", "[vehicle][cvode]") {
  Plant plant;  // diagonal J: e1 is a principal axis, so Ω stays w e1 without torque
  const Spin s{30.0, plant.m, 4.0, so3_exp(Vec3d(0.2, -0.1, 0.3))};
  RigidBodyState<double> x0{Vec3d(0.1, 0.2, -0.3), Vec3d(0.5, -0.2, 0.1), s.R0, Vec3d(s.w, 0, 0)};
  CvodeSettings cv;
  cv.rtol = cv.atol = 1e-12;
  const double T = 0.75;
  std::vector<RigidBodyState<double>> out;
  CvodeStats st;
  REQUIRE(integrate_open_loop(plant, cv, x0, {T}, &spinning_thrust, &s, out, st).ok());
  // R(t) = R0 exp(w t e1^): R(t) e3 = R0 (0, −sin wt, cos wt); integrate twice
  const double w = s.w, c = std::cos(w * T), sn = std::sin(w * T);
  const Vec3d int1 = s.R0 * Vec3d(0, (c - 1) / w, sn / w);
  const Vec3d int2 = s.R0 * Vec3d(0, (sn - w * T) / (w * w), (1 - c) / (w * w));
  const Vec3d v = x0.v + plant.g * T * Vec3d::UnitZ() - s.f / s.m * int1;
  const Vec3d b = x0.b + x0.v * T + 0.5 * plant.g * T * T * Vec3d::UnitZ() - s.f / s.m * int2;
  CHECK((out[0].v - v).norm() < 1e-9 * v.norm());
  CHECK((out[0].b - b).norm() < 1e-9 * b.norm());
  // holding the inertial vector f R_0 e3 instead (the LGVI model's assumption) is far off
  const Vec3d v_force = x0.v + plant.g * T * Vec3d::UnitZ() - s.f / s.m * T * s.R0.col(2);
  CHECK((v_force - v).norm() > 1.0);
}

TEST_CASE("CVODE sampled-data loop holds f_k and tau_k: each interval = an independent integration of the physical hold", "[vehicle][cvode]") {
  Problem pb = tracking_problem();
  pb.scenario.tf = 0.3;
  pb.cvode.rtol = pb.cvode.atol = 1e-12;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  CvodeStats st;
  const RolloutResult res = rollout_cvode(pb, Scheme::discrete, CvodeMode::sampled, ws, st);
  REQUIRE(res.ok());
  double worst = 0;
  for (long k = 0; k + 1 < res.rows; k += 3) {
    const auto& r = ws.rows[k];
    const RigidBodyState<double> x = rk4_held_thrust(pb.plant, {r.b, r.v, r.R, r.Omega}, r.f_applied, r.tau_applied, pb.scenario.dt);
    worst = std::max(worst, (x.b - ws.rows[k + 1].b).norm() + (x.v - ws.rows[k + 1].v).norm());
  }
  INFO("largest difference over an interval: " << worst);
  CHECK(worst < 1e-9);
  // cvode.hold = "force" holds f_k R_k e3 instead: a different trajectory
  Problem force = pb;
  force.cvode.hold = CvodeHold::force;
  RolloutWorkspace<double> wf;
  wf.prepare(force);
  REQUIRE(rollout_cvode(force, Scheme::discrete, CvodeMode::sampled, wf, st).ok());
  CHECK((wf.rows[res.rows - 1].b - ws.rows[res.rows - 1].b).norm() > 1e-5);
}

TEST_CASE("[vehicle] equal to [plant] and off-by-default features leave every bit of the run as without them", "[vehicle]") {
  const Problem base = tracking_problem();
  std::vector<Problem> same(4, base);
  same[0].vehicle.m = base.plant.m;
  same[0].vehicle.J = base.plant.J;
  same[1].vehicle.actuators.delay_steps = 0;
  same[1].vehicle.actuators.motor_tau = 0;
  same[2].sensor.seed = 99;  // zero standard deviations
  same[3] = parse_problem(problem_to_toml(base), "roundtrip.toml");  // the written [vehicle] / [sensor]
  RolloutWorkspace<double> w0;
  w0.prepare(base);
  const RolloutResult r0 = rollout(base, Scheme::discrete, w0);
  REQUIRE(r0.ok());
  for (const Problem& p : same) {
    RolloutWorkspace<double> w;
    w.prepare(p);
    REQUIRE(rollout(p, Scheme::discrete, w).rows == r0.rows);
    CHECK(same_rows(w0, w, r0.rows));
  }
  Problem cv = base;
  cv.scenario.tf = 0.2;
  Problem cv_same = cv;
  cv_same.vehicle.m = cv.plant.m;
  RolloutWorkspace<double> a, b;
  a.prepare(cv);
  b.prepare(cv_same);
  CvodeStats st;
  const RolloutResult ra = rollout_cvode(cv, Scheme::discrete, CvodeMode::sampled, a, st);
  REQUIRE(rollout_cvode(cv_same, Scheme::discrete, CvodeMode::sampled, b, st).rows == ra.rows);
  CHECK(same_rows(a, b, ra.rows));
}

TEST_CASE("a vehicle 10% heavier with 20% more inertia: the plant steps with it, the laws with the model", "[vehicle]") {
  Problem matched = tracking_problem();
  Problem heavy = matched;
  heavy.vehicle.m = 4.4;
  heavy.vehicle.J = 1.2 * matched.plant.J;
  RolloutWorkspace<double> wm, wh;
  wm.prepare(matched);
  wh.prepare(heavy);
  const RolloutResult rm = rollout(matched, Scheme::discrete, wm), rh = rollout(heavy, Scheme::discrete, wh);
  REQUIRE(rm.ok());
  REQUIRE(rh.ok());
  // every step is (15) with the vehicle's m and J and the applied inputs: an independent re-step
  const Plant v = heavy.vehicle_plant();
  const Mat3d J_inv = v.J.inverse();
  double worst = 0;
  for (long k = 0; k + 1 < rh.rows; ++k) {
    const auto& r = wh.rows[k];
    const RigidBodyState<double> next =
        lgvi_step(v, J_inv, heavy.scenario.dt, {r.b, r.v, r.R, r.Omega}, so3_exp(heavy.scenario.dt * r.Omega),
                  Vec3d(r.f * r.R.col(2)), r.tau, Vec3d::Zero().eval(), Vec3d::Zero().eval());
    worst = std::max(worst, (next.b - wh.rows[k + 1].b).norm() + (next.Omega - wh.rows[k + 1].Omega).norm());
  }
  CHECK(worst < 1e-12);
  const RunSummary sm = summarize(matched, Scheme::discrete, rm, wm), sh = summarize(heavy, Scheme::discrete, rh, wh);
  INFO("final position error: matched " << sm.final_position_error << " m, mismatched " << sh.final_position_error << " m");
  CHECK(sm.final_position_error < 1e-7);
  CHECK(sh.final_position_error > 1e-3);  // the issue measured ~7e-3 m
  CHECK(sh.final_position_error < 5e-2);
}

TEST_CASE("saturation: no applied input outside its range, and the clipped steps are counted", "[vehicle]") {
  Problem pb = tracking_problem();
  pb.vehicle.actuators.thrust_max = 45.0;
  pb.vehicle.actuators.thrust_min = 20.0;
  pb.vehicle.actuators.torque_max = Vec3d(0.6, 0.6, 0.3);
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  REQUIRE(res.rows > 10);
  long clipped = 0;
  bool inside = true;
  for (long k = 0; k + 1 < res.rows; ++k) {
    const auto& r = ws.rows[k];
    inside = inside && r.f_applied <= 45.0 && r.f_applied >= 20.0 && std::fabs(r.tau_applied(0)) <= 0.6 &&
             std::fabs(r.tau_applied(1)) <= 0.6 && std::fabs(r.tau_applied(2)) <= 0.3;
    clipped += r.clipped;
  }
  CHECK(inside);
  CHECK(clipped > 0);
  CHECK(summarize(pb, Scheme::discrete, res, ws).clipped_steps == clipped);
  CHECK(summarize(pb, Scheme::discrete, res, ws).max_thrust > 45.0);  // the law asked for more
}

TEST_CASE("the first-order lag matches its closed-form step response, and the delay line shifts by d steps", "[vehicle]") {
  ActuatorLimits lim;
  lim.motor_tau = 0.05;
  const double dt = 0.01;
  Command<double> trim;
  trim.f = 39.24;
  std::vector<Command<double>> line;
  ActuatorChain<double> chain(lim, trim, dt, line);
  Command<double> step;
  step.f = 50.0;
  step.tau = Vec3d(0.2, -0.1, 0.05);
  for (long k = 0; k < 40; ++k) {
    const AppliedInput<double> in = chain.apply(k, step, false);
    // a(t) = c + (a0 − c) e^{−t/τ}; the mean over [kΔt, (k+1)Δt]
    const double t0 = k * dt, t1 = t0 + dt, tau = lim.motor_tau;
    const double mean = step.f + (trim.f - step.f) * tau / dt * (std::exp(-t0 / tau) - std::exp(-t1 / tau));
    CHECK(in.mean.f == Approx(mean).epsilon(1e-12));
    CHECK(in.start.f == Approx(step.f + (trim.f - step.f) * std::exp(-t0 / tau)).epsilon(1e-12));
    CHECK(in.mean.tau(0) == Approx(0.2 * (1 - tau / dt * (std::exp(-t0 / tau) - std::exp(-t1 / tau)))).epsilon(1e-12));
  }
  // delay: the command computed at k is applied at k + 3; the trim before
  ActuatorLimits delayed;
  delayed.delay_steps = 3;
  ActuatorChain<double> d(delayed, trim, dt, line);
  for (long k = 0; k < 10; ++k) {
    Command<double> c;
    c.f = 100.0 + k;
    const AppliedInput<double> in = d.apply(k, c, false);
    CHECK(in.mean.f == (k < 3 ? trim.f : 100.0 + (k - 3)));
  }
  // in a rollout: applied f at k is the law's f at k − 3
  Problem pb = tracking_problem();
  pb.vehicle.actuators.delay_steps = 3;
  pb.scenario.tf = 0.5;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  REQUIRE(res.rows > 10);
  for (long k = 3; k + 1 < res.rows; ++k) CHECK(ws.rows[k].f_applied == ws.rows[k - 3].f);
}

TEST_CASE("sensor noise: the laws read it, V is scored on the true state, a seed reproduces", "[vehicle]") {
  Problem pb = tracking_problem();
  pb.scenario.tf = 1.0;
  pb.sensor.position = 1e-3;
  pb.sensor.attitude = 2e-3;
  pb.sensor.angular_velocity = 1e-2;
  pb.sensor.seed = 5;
  RolloutWorkspace<double> a, b, c;
  a.prepare(pb);
  b.prepare(pb);
  const RolloutResult ra = rollout(pb, Scheme::discrete, a);
  REQUIRE(ra.ok());
  REQUIRE(rollout(pb, Scheme::discrete, b).rows == ra.rows);
  CHECK(same_rows(a, b, ra.rows));
  Problem other = pb;
  other.sensor.seed = 6;
  c.prepare(other);
  rollout(other, Scheme::discrete, c);
  CHECK((c.rows[ra.rows - 1].b - a.rows[ra.rows - 1].b).norm() > 1e-9);
  for (long k = 0; k < ra.rows; k += 17) {
    const auto& r = a.rows[k];
    const Vec3d e = r.b - r.bd;
    CHECK(r.V_pos == Approx(0.5 * e.dot(pb.discrete.P * e)).epsilon(1e-12));  // the true b, not the measured one
    CHECK(r.att_err == Approx(attitude_error_angle(Mat3d(r.Rd.transpose() * r.R))).epsilon(1e-12).margin(1e-15));
  }
  // measurement noise of the attitude has the documented RMS angle
  double sum = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const RigidBodyState<double> x{Vec3d::Zero(), Vec3d::Zero(), Mat3d::Identity(), Vec3d::Zero()};
    const double angle = so3_log(pb.sensor.measure<double>(x, k).R).norm();
    sum += angle * angle;
  }
  CHECK(std::sqrt(sum / n) == Approx(pb.sensor.attitude).epsilon(0.05));
}

TEST_CASE("[vehicle] and [sensor] keys: rules and round trip", "[vehicle][problem]") {
  const std::string paper = std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix.toml";
  auto error_of = [&](const std::string& set) {
    try {
      load_problem(paper, {set});
    } catch (const ProblemError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error_of("vehicle.m=0").find("vehicle.m: must be > 0") != std::string::npos);
  CHECK(error_of("vehicle.J=[1,-1,1]").find("vehicle.J: must be positive definite") != std::string::npos);
  CHECK(error_of("vehicle.torque_max=[1,0,1]").find("vehicle.torque_max") != std::string::npos);
  CHECK(error_of("vehicle.motor_tau=-1").find("vehicle.motor_tau") != std::string::npos);
  CHECK(error_of("vehicle.delay_steps=-1").find("vehicle.delay_steps") != std::string::npos);
  CHECK(error_of("sensor.attitude_std=-0.1").find("sensor.attitude_std") != std::string::npos);
  CHECK(error_of("cvode.hold=sideways").find("cvode.hold") != std::string::npos);
  const Problem p = load_problem(paper, {"vehicle.m=4.4", "vehicle.thrust_max=60", "vehicle.delay_steps=2",
                                         "sensor.velocity_std=0.01", "sensor.seed=3"});
  const Problem back = parse_problem(problem_to_toml(p), "back.toml");
  CHECK(back.vehicle.m == 4.4);
  CHECK(back.vehicle_plant().J == p.plant.J);
  CHECK(*back.vehicle.actuators.thrust_max == 60.0);
  CHECK(!back.vehicle.actuators.thrust_min);
  CHECK(back.vehicle.actuators.delay_steps == 2);
  CHECK(back.sensor.velocity == 0.01);
  CHECK(back.sensor.seed == 3);
}
