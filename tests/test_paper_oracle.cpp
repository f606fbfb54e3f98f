// src's laws and plant against tests/paper_oracle.hpp, a second implementation written from the
// paper's equations in long double (independent side: no src/ header, the printed (55), its own
// Rodrigues and Cramer). First one step at random states and gains, then every step of closed-loop
// rollouts: the oracle's law at the recorded state gives the recorded command, and the oracle's
// plant from row k with the applied command gives row k+1.
#include <catch2/catch.hpp>
#include <cmath>

#include "src/attitude_law.hpp"
#include "src/desired_attitude.hpp"
#include "src/plant.hpp"
#include "src/position_law.hpp"
#include "src/rollout.hpp"
#include "tests/oracle_convert.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;
using test::to_e;
using test::to_o;

namespace {
/// |src − oracle| relative to `scale` (the size of the terms the result is a difference of).
double rel(const Vec3d& src, const oracle::V3& ref, double scale) { return (src - to_e(ref)).norm() / scale; }

Mat3d random_rotation(test::Rng& rng) { return to_e(oracle::expm(to_o(rng.vec(2.0)))); }

/// The helix of section 8 and its acceleration, written here: b_d = [0.4 sin πt, 0.6 cos πt, 0.4 t].
Vec3d helix(double t) { return Vec3d(0.4 * std::sin(M_PI * t), 0.6 * std::cos(M_PI * t), 0.4 * t); }
Vec3d helix_velocity(double t) { return Vec3d(0.4 * M_PI * std::cos(M_PI * t), -0.6 * M_PI * std::sin(M_PI * t), 0.4); }
Vec3d helix_acceleration(double t) {
  return Vec3d(-0.4 * M_PI * M_PI * std::sin(M_PI * t), -0.6 * M_PI * M_PI * std::cos(M_PI * t), 0.0);
}
}  // namespace

TEST_CASE("one step of each law and of the plant equals the oracle at random states and gains", "[oracle]") {
  test::Rng rng{2026};
  double worst_pos = 0, worst_att = 0, worst_cpos = 0, worst_catt = 0, worst_plant = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Problem pb;
    DiscreteGains& g = pb.discrete;
    g.p = 1.05 + 0.9 * rng.uniform01();
    g.beta = 0.001 + 0.2 * rng.uniform01();
    g.kappa = 0.001 + 0.2 * rng.uniform01();
    g.kl = 0.01 + 0.99 * rng.uniform01();
    g.Gamma = 0.01 + rng.uniform01();
    g.P = (2 + 3 * rng.uniform01()) * Mat3d::Identity();
    g.P(0, 1) = g.P(1, 0) = 0.5 * rng.uniform01();
    ContinuousGains& c = pb.continuous;
    c.p = 1.05 + 0.9 * rng.uniform01();
    c.kt = 0.2 + rng.uniform01();
    c.kr = 0.01 + 0.2 * rng.uniform01();
    c.kp = 1.5 + 4 * rng.uniform01();
    c.Pr(1, 2) = c.Pr(2, 1) = 0.7 * rng.uniform01();
    pb.plant.J(0, 1) = pb.plant.J(1, 0) = 0.004 * rng.uniform01();
    const double dt = rng.uniform01() < 0.5 ? 0.01 : 0.05;
    const Plant& plant = pb.plant;

    const Vec3d b = rng.vec(1.0), v = rng.vec(1.0);
    const Vec3d bd0 = rng.vec(1.0);
    const Vec3d bd1 = bd0 + dt * rng.vec(1.0), bd2 = bd1 + dt * rng.vec(1.0);
    INFO("trial " << trial);

    // discrete position law (37), (47), (55)
    const PositionErrors<double> e = discrete_position_errors(b, v, bd0, bd1, bd2, dt);
    const DiscretePositionOut<double> pos = discrete_position_law(g, plant, e, v, dt);
    REQUIRE(pos.status.ok());
    const oracle::PositionErrors eo = oracle::position_errors(to_o(b), to_o(v), to_o(bd0), to_o(bd1), to_o(bd2), dt);
    // φ = (m/Δt)(v + Δt g e3 − v_d,k+1 − ṽ_{k+1}): terms of size m(|v| + Δt g + |v_d|)/Δt
    const double pos_scale = plant.m * (v.norm() + dt * plant.g + e.vd_next.norm() + pos.v_err_next.norm()) / dt;
    worst_pos = std::max(worst_pos, rel(pos.phi, oracle::position_force(to_o(g), to_o(plant), eo, to_o(v), dt), pos_scale));
    CHECK(rel(pos.l, oracle::l_k(to_o(g), eo, dt), pos.l.norm()) <= 1e-12);

    // discrete attitude law (63), (69), (62), (79), (80)
    const Mat3d R = random_rotation(rng), Rd0 = random_rotation(rng);
    const Vec3d Omega = rng.vec(2.0), Omegad0 = rng.vec(1.0), Omegad1 = rng.vec(1.0);
    const Mat3d Rd1 = Rd0 * to_e(oracle::expm(to_o(Vec3d(dt * Omegad0))));
    AttitudeLawInput<double> in;
    in.Q = Rd0.transpose() * R;
    in.F = so3_exp(Vec3d(dt * Omega));
    in.Q_next = (Rd0.transpose() * Rd1).transpose() * in.Q * in.F;
    in.Omega = Omega;
    in.Omegad = Omegad0;
    in.Omegad_next = Omegad1;
    const DiscreteAttitudeOut<double> att = discrete_attitude_law(g, plant.J, in, dt);
    REQUIRE(att.status.ok());
    const oracle::AttitudeStep ao = oracle::attitude_step(to_o(g), to_o(plant.J), dt, to_o(R), to_o(Omega), to_o(Rd0),
                                                          to_o(Omegad0), to_o(Rd1), to_o(Omegad1));
    // u = JΩ_{k+1} − FᵀJΩ_k: a difference of terms of size |J|(|Ω_{k+1}| + |Ω_k|)
    const double att_scale = plant.J.norm() * (att.Omega_next.norm() + Omega.norm()) / dt;
    worst_att = std::max(worst_att, rel(att.tau, ao.tau, att_scale));
    CHECK(rel(att.psi, ao.psi, att.omega.norm() + Omegad0.norm()) <= 1e-14);
    CHECK(att.Phi == Approx(double(ao.Phi)).epsilon(1e-13));

    // continuous position law (91), (94), (95)
    const Vec3d ad = rng.vec(3.0);
    const ContinuousPositionOut<double> cpos = continuous_position_law(c, plant, Vec3d(b - bd0), Vec3d(v - bd1), ad);
    REQUIRE(cpos.status.ok());
    const double cpos_scale = cpos.phi.norm() + plant.m * (plant.g + ad.norm());
    worst_cpos = std::max(worst_cpos, rel(cpos.phi, oracle::continuous_force(to_o(c), to_o(plant), to_o(Vec3d(b - bd0)),
                                                                            to_o(Vec3d(v - bd1)), to_o(ad)), cpos_scale));

    // continuous attitude torque, the derived form
    const Vec3d Omegad_dot = rng.vec(2.0);
    const ContinuousAttitudeOut<double> catt =
        continuous_attitude_law(c, plant.J, in.Q, Omega, Omegad0, Omegad_dot, ContinuousTorque::derived);
    REQUIRE(catt.status.ok());
    const Vec3d catt_o = to_e(oracle::continuous_torque(to_o(c), to_o(plant.J), to_o(in.Q), to_o(Omega),
                                                        to_o(Omegad0), to_o(Omegad_dot)));
    const double catt_scale = catt.tau.norm() + plant.J.norm() * (Omega.squaredNorm() + Omegad_dot.norm()) + c.kp * c.K.norm();
    worst_catt = std::max(worst_catt, (catt.tau - catt_o).norm() / catt_scale);

    // LGVI plant (15)
    RigidBodyState<double> x{b, v, R, Omega};
    const Vec3d force = rng.vec(60.0), tau = rng.vec(2.0);
    const RigidBodyState<double> n =
        lgvi_step<double>(plant, Mat3d(plant.J.inverse()), dt, x, so3_exp(Vec3d(dt * Omega)), force, tau, Vec3d::Zero(), Vec3d::Zero());
    const oracle::State no = oracle::lgvi_step(to_o(plant), dt, {to_o(b), to_o(v), to_o(R), to_o(Omega)}, to_o(force), to_o(tau));
    worst_plant = std::max({worst_plant, rel(n.b, no.b, b.norm() + dt * v.norm()),
                            rel(n.v, no.v, v.norm() + dt * (plant.g + force.norm() / plant.m)),
                            (n.R - to_e(no.R)).norm(), rel(n.Omega, no.Omega, Omega.norm() + dt * tau.norm() / plant.J.norm())});
  }
  INFO("worst relative differences: position law " << worst_pos << ", attitude law " << worst_att
       << ", continuous position " << worst_cpos << ", continuous attitude " << worst_catt << ", plant " << worst_plant);
  CHECK(worst_pos <= 1e-12);
  CHECK(worst_att <= 1e-13);
  CHECK(worst_cpos <= 1e-13);
  CHECK(worst_catt <= 1e-13);
  CHECK(worst_plant <= 1e-14);
}

namespace {
struct Case {
  const char* name;
  Scheme scheme;
  Coupling coupling;
  double kl;
};

/// Every row of a rollout of the paper's problem against the oracle: the law at row k's state
/// (with the recorded desired attitude and rates as its reference) gives row k's command, and the
/// plant from row k under the applied command gives row k+1's state.
void check_rows_against_oracle(const Case& cs) {
  Problem pb;
  pb.options.coupling = cs.coupling;
  pb.discrete.kl = cs.kl;
  pb.scenario.tf = 2.0;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, cs.scheme, ws);
  REQUIRE(res.ok());
  const double dt = pb.scenario.dt;
  const oracle::Vehicle veh = to_o(pb.plant);
  const bool fully = cs.coupling == Coupling::fully_actuated;
  double worst_force = 0, worst_tau = 0, worst_state = 0;
  long checked = 0;
  for (long k = 0; k + 2 < res.rows; ++k) {
    const auto& r = ws.rows[k];
    const auto& r1 = ws.rows[k + 1];
    const double t = k * dt;
    REQUIRE((r.bd - helix(t)).norm() <= 1e-15);
    Vec3d force_o, tau_o;
    double force_scale, tau_scale;
    if (cs.scheme == Scheme::discrete) {
      const oracle::PositionErrors e = oracle::position_errors(to_o(r.b), to_o(r.v), to_o(helix(t)), to_o(helix(t + dt)),
                                                               to_o(helix(t + 2 * dt)), dt);
      force_o = to_e(oracle::position_force(to_o(pb.discrete), veh, e, to_o(r.v), dt));
      force_scale = pb.plant.m * (r.v.norm() + dt * pb.plant.g + r1.v.norm()) / dt;
      tau_o = to_e(oracle::attitude_step(to_o(pb.discrete), veh.J, dt, to_o(r.R), to_o(r.Omega), to_o(r.Rd),
                                         to_o(r.Omegad), to_o(r1.Rd), to_o(r1.Omegad))
                       .tau);
      tau_scale = pb.plant.J.norm() * (r.Omega.norm() + r1.Omega.norm()) / dt;
    } else {
      force_o = to_e(oracle::continuous_force(to_o(pb.continuous), veh, to_o(Vec3d(r.b - helix(t))),
                                              to_o(Vec3d(r.v - helix_velocity(t))), to_o(helix_acceleration(t))));
      force_scale = r.phi.norm() + pb.plant.m * pb.plant.g;
      // Ω̇_d,k = (Ω_d,k+1 − Ω_d,k)/Δt, the predictive default
      tau_o = to_e(oracle::continuous_torque(to_o(pb.continuous), veh.J, to_o(Mat3d(r.Rd.transpose() * r.R)), to_o(r.Omega),
                                             to_o(r.Omegad), to_o(Vec3d((r1.Omegad - r.Omegad) / dt))));
      tau_scale = r.tau.norm() + pb.plant.J.norm() * (r.Omega.squaredNorm() + (r1.Omegad - r.Omegad).norm() / dt) +
                  pb.continuous.kp * pb.continuous.K.norm();
    }
    worst_force = std::max(worst_force, (r.phi - force_o).norm() / force_scale);
    worst_tau = std::max(worst_tau, (r.tau - tau_o).norm() / tau_scale);
    // the plant: the underactuated vehicle applies f_k R_k e3, the fully actuated one φ_k
    const Vec3d applied = fully ? r.phi : Vec3d(r.f_applied * r.R.col(2));
    if (!fully) CHECK(r.f_applied == r.f);
    const oracle::State n = oracle::lgvi_step(veh, dt, {to_o(r.b), to_o(r.v), to_o(r.R), to_o(r.Omega)}, to_o(applied),
                                              to_o(r.tau_applied));
    worst_state = std::max({worst_state, rel(r1.b, n.b, r.b.norm() + dt * r.v.norm()),
                            rel(r1.v, n.v, r.v.norm() + dt * (pb.plant.g + applied.norm() / pb.plant.m)),
                            (r1.R - to_e(n.R)).norm(),
                            rel(r1.Omega, n.Omega, r.Omega.norm() + dt * r.tau_applied.norm() / pb.plant.J.norm())});
    ++checked;
  }
  INFO(cs.name << ": " << checked << " steps; worst relative differences: force " << worst_force << ", torque "
               << worst_tau << ", next state " << worst_state);
  CHECK(checked > 150);
  CHECK(worst_force <= 1e-12);
  CHECK(worst_tau <= 1e-12);
  CHECK(worst_state <= 1e-14);
}
}  // namespace

// The desired attitude against the oracle's construction, and against what it means: R_d e3 = φ/|φ|
// and R_d e1 = the heading b1c's part normal to it, normalised (the yaw the user asked for, not π
// away), at random forces and headings.
TEST_CASE("the desired attitude equals the oracle's [b2 x b3, b2, b3] and points R_d e1 at the heading", "[oracle]") {
  test::Rng rng{21};
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3d phi = Vec3d(0, 0, 10) + rng.vec(i % 2 ? 8.0 : 1.0);
    const Vec3d heading = i % 4 == 0 ? Vec3d(1, 0, 0) : Vec3d(rng.vec(1.0));
    const DesiredAttitude<double> d = desired_attitude(phi, heading);
    REQUIRE(d.status.ok());
    const Mat3d Rd = to_e(oracle::desired_attitude(to_o(phi), to_o(heading)));
    worst = std::max(worst, (d.Rd - Rd).norm());
    // independent of both constructions: R_d e1 is the heading's part normal to b3, normalised
    const Vec3d b3 = phi.normalized(), h_perp = heading - heading.dot(b3) * b3;
    CHECK((d.Rd.col(0) - h_perp.normalized()).norm() <= 1e-14);
    CHECK((d.Rd.col(2) - b3).norm() <= 1e-15);
  }
  INFO("worst |R_d src - R_d oracle|_F " << worst);
  CHECK(worst <= 1e-14);
}

TEST_CASE("every step of closed-loop rollouts follows the oracle's law and plant", "[oracle]") {
  for (const Case& cs : {Case{"discrete, underactuated", Scheme::discrete, Coupling::underactuated, 0.01},
                         Case{"discrete, underactuated, kl = 0.5", Scheme::discrete, Coupling::underactuated, 0.5},
                         Case{"discrete, fully actuated", Scheme::discrete, Coupling::fully_actuated, 0.5},
                         Case{"continuous, underactuated", Scheme::continuous, Coupling::underactuated, 0.01}}) {
    check_rows_against_oracle(cs);
  }
}
