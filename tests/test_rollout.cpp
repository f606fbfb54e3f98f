// Closed-loop rollouts: hover stays at hover, statuses (singular, diverged) are
// reported rather than NaN, disturbances are reproducible, the Lyapunov columns are
// what they claim, and a Jet rollout agrees with the double one.
#include <ceres/jet.h>

#include <catch2/catch.hpp>

#include "src/run_summary.hpp"
#include "src/rollout.hpp"
#include "tests/oracle_convert.hpp"

using namespace ftstune;
using test::to_o;

namespace {
Problem hover_problem() {
  Problem pb;
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.reference.point = Vec3d(0.5, -1.0, -2.0);
  pb.scenario.b0 = pb.scenario.reference.point;
  pb.scenario.v0.setZero();
  pb.scenario.tf = 5.0;
  return pb;
}
}  // namespace

TEST_CASE("hover: at rest on a hover reference the vehicle stays there to rounding", "[rollout]") {
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    for (Coupling coupling : {Coupling::underactuated, Coupling::fully_actuated}) {
      for (ThrustMode thrust : {ThrustMode::norm, ThrustMode::projection}) {
        Problem pb = hover_problem();
        pb.options.coupling = coupling;
        pb.options.thrust = thrust;
        RolloutWorkspace<double> ws;
        ws.prepare(pb);
        const RolloutResult res = rollout(pb, scheme, ws);
        INFO(to_string(scheme) << " " << to_string(coupling) << " " << to_string(thrust) << ": " << res.status.message());
        REQUIRE(res.status == StatusCode::ok);
        double worst_b = 0, worst_R = 0, worst_f = 0, worst_tau = 0;
        for (long k = 0; k < res.rows; ++k) {
          const auto& r = ws.rows[k];
          worst_b = std::max(worst_b, (r.b - r.bd).norm() + r.v.norm());
          worst_R = std::max(worst_R, (r.R - Mat3d::Identity()).norm() + r.Omega.norm());
          worst_f = std::max(worst_f, std::fabs(r.f - pb.plant.m * pb.plant.g));
          worst_tau = std::max(worst_tau, r.tau.norm());
        }
        CHECK(worst_b < 1e-12);
        CHECK(worst_R < 1e-12);
        CHECK(worst_f < 1e-11);
        CHECK(worst_tau < 1e-11);
      }
    }
  }
}

TEST_CASE("a singular law is reported as a status with the step, not NaN", "[rollout]") {
  Problem pb;
  pb.scenario.b0 = pb.scenario.reference.at(0.0).b;  // b_err = 0 exactly
  pb.scenario.v0 = Vec3d(0.3, 0.0, 0.0);              // v_err != 0
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  CHECK(res.status == StatusCode::singular);
  CHECK(res.step == 0);
  CHECK(res.rows == 0);
  CHECK(std::string(res.status.message()).find("singular") != std::string::npos);
}

TEST_CASE("a diverging rollout stops with status diverged and finite rows", "[rollout]") {
  Problem pb;
  pb.scenario.dt = 0.1;
  pb.scenario.tf = 50.0;
  pb.continuous.kt = 40.0;  // far too stiff for a 0.1 s zero-order hold
  pb.continuous.Pr = 40.0 * Mat3d::Identity();
  pb.options.max_position_error = 100.0;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::continuous, ws);
  INFO(res.status.message());
  REQUIRE(res.status == StatusCode::diverged);
  CHECK(res.step > 0);
  for (long k = 0; k < res.rows; ++k) {
    CHECK(ws.rows[k].b.allFinite());
    CHECK(std::isfinite(ws.rows[k].V()));
  }
  const RunSummary s = summarize(pb, Scheme::continuous, res, ws);
  CHECK(std::isfinite(s.total.dV_max));
  CHECK_FALSE(s.settling_time.has_value());
}

TEST_CASE("random disturbances: bounded, reproducible from the seed, different across seeds", "[rollout][disturbance]") {
  Disturbance d;
  d.kind = DisturbanceKind::random;
  d.bound = 0.3;
  d.seed = 2024;
  Disturbance d2 = d;
  d2.seed = 2025;
  int differ = 0;
  for (long k = 0; k < 1000; ++k) {
    const Vec3d x = d.at(0.01 * k, k);
    CHECK(x.norm() <= 0.3);
    CHECK((x - d.at(0.01 * k, k)).norm() == 0.0);
    if ((x - d2.at(0.01 * k, k)).norm() > 0) ++differ;
  }
  CHECK(differ == 1000);
  // a disturbed rollout is reproducible, and differs from the undisturbed one
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.disturbance.torque = d;
  RolloutWorkspace<double> a, b, c;
  a.prepare(pb);
  b.prepare(pb);
  rollout(pb, Scheme::discrete, a);
  rollout(pb, Scheme::discrete, b);
  Problem clean = pb;
  clean.disturbance.torque = Disturbance{};
  c.prepare(clean);
  rollout(clean, Scheme::discrete, c);
  CHECK((a.rows.back().R - b.rows.back().R).norm() == 0.0);
  CHECK((a.rows.back().R - c.rows.back().R).norm() > 1e-6);
}

TEST_CASE("Lyapunov columns are the spec's functions of the recorded state", "[rollout]") {
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 1.0;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  REQUIRE(rollout(pb, Scheme::discrete, ws).status == StatusCode::ok);
  int morse_checked = 0;
  for (long k = 0; k < ws.steps; k += 7) {
    const auto& r = ws.rows[k];
    const Vec3d b_err = r.b - r.bd;
    CHECK(r.V_pos == Approx(0.5 * b_err.dot(pb.discrete.P * b_err)).epsilon(1e-12));
    const Mat3d Q = r.Rd.transpose() * r.R;
    // independent side: k_p Σ k_i (1 − Q_ii) as (66) prints it, Q formed in long double (accurate
    // to ~1e-19 absolute, so to 1e-9 relative wherever V_morse is above the R's own rounding, ~1e-15)
    const oracle::M3 Ql = oracle::transpose(to_o(r.Rd)) * to_o(r.R);
    const double morse_direct = double(pb.discrete.kp * oracle::morse(Ql, to_o(pb.discrete.K)));
    CHECK(r.V_morse == Approx(morse_direct).epsilon(1e-9).margin(1e-14));
    if (morse_direct > 1e-6) ++morse_checked;
    CHECK(r.V_psi == Approx(0.5 * r.psi.dot(pb.plant.J * r.psi)).epsilon(1e-12));
    CHECK((r.omega - (r.Omega - Q.transpose() * r.Omegad)).norm() < 1e-12);
    CHECK(r.att_err == Approx(std::acos(std::clamp((Q.trace() - 1) / 2, -1.0, 1.0))).margin(1e-7));
  }
  CHECK(morse_checked > 10);  // the relative test bit on most rows, not only the margin
}

TEST_CASE("every option runs: lagged, backward rates, literal torque, projection thrust", "[rollout]") {
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 1.0;
  pb.options.desired_attitude = DesiredAttitudeMode::lagged;
  pb.options.desired_rates = DesiredRates::backward;
  pb.options.continuous_torque = ContinuousTorque::literal;
  pb.options.thrust = ThrustMode::projection;
  for (Scheme s : {Scheme::discrete, Scheme::continuous}) {
    RolloutWorkspace<double> ws;
    ws.prepare(pb);
    const RolloutResult res = rollout(pb, s, ws);
    INFO(to_string(s) << ": " << res.status.message());
    CHECK(res.status == StatusCode::ok);
    CHECK(ws.rows[0].Omegad.norm() == 0.0);  // Ω_d,0 = 0 in lagged / backward modes
  }
}

TEST_CASE("a Jet rollout equals the double rollout and its derivative matches central differences", "[rollout][jet]") {
  using Jet = ceres::Jet<double, 1>;
  Problem pb;
  pb.discrete.kl = 0.4;
  pb.scenario.tf = 0.5;
  RolloutWorkspace<double> wd;
  wd.prepare(pb);
  REQUIRE(rollout(pb, Scheme::discrete, wd).status == StatusCode::ok);
  RolloutWorkspace<Jet> wj;
  wj.prepare(pb);
  DiscreteGainsT<Jet> g = pb.discrete.cast<Jet>();
  g.kl = Jet(pb.discrete.kl, 0);
  const auto res = rollout<Jet>(closed_loop_model<Jet>(pb, Scheme::discrete, pb.plant.cast<Jet>(), g,
                                                     pb.continuous.cast<Jet>()),
                                initial_state<Jet>(pb), wj);
  REQUIRE(res.status == StatusCode::ok);
  const long N = wd.steps;
  CHECK(std::fabs(wj.rows[N].b(0).a - wd.rows[N].b(0)) < 1e-12);
  CHECK(std::fabs(wj.rows[N].att_err.a - wd.rows[N].att_err) < 1e-12);
  auto final_att = [&](double kl) {
    Problem p2 = pb;
    p2.discrete.kl = kl;
    RolloutWorkspace<double> w;
    w.prepare(p2);
    rollout(p2, Scheme::discrete, w);
    return w.rows[N].att_err;
  };
  const double h = 1e-6;
  const double fd = (final_att(pb.discrete.kl + h) - final_att(pb.discrete.kl - h)) / (2 * h);
  CHECK(wj.rows[N].att_err.v(0) == Approx(fd).epsilon(1e-5));
}

TEST_CASE("reusing the step-ahead predictions changes no bit of the trajectory", "[rollout]") {
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    for (bool disturbed : {false, true}) {
      Problem pb;
      pb.discrete.kl = 0.7;
      pb.options.thrust = ThrustMode::projection;
      if (disturbed) {
        pb.disturbance.force.kind = DisturbanceKind::sinusoidal;
        pb.disturbance.force.vector = Vec3d(0.5, -0.2, 0.1);
        pb.disturbance.force.omega = 3.0;
      }
      RolloutWorkspace<double> a, b;
      a.prepare(pb);
      b.prepare(pb);
      const RolloutResult ra = rollout(pb, scheme, a, true);
      const RolloutResult rb = rollout(pb, scheme, b, false);
      REQUIRE(ra.rows == rb.rows);
      bool identical = true;
      for (long k = 0; k < ra.rows; ++k) {
        const auto &x = a.rows[k], &y = b.rows[k];
        identical = identical && (x.b.array() == y.b.array()).all() && (x.R.array() == y.R.array()).all() &&
                    (x.Omega.array() == y.Omega.array()).all() && (x.tau.array() == y.tau.array()).all() &&
                    x.f == y.f && x.V() == y.V();
      }
      INFO(to_string(scheme) << (disturbed ? " disturbed" : " undisturbed"));
      CHECK(identical);
    }
  }
}
