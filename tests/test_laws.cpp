// The laws at single points: the safe form of (47) against the literal (55)/(47),
// exactly-zero errors, the reported singularity, z_K at s_K = 0 (values and Jet
// derivatives finite), and the continuous laws' analytic V̇ (section 7).
#include <ceres/jet.h>

#include <catch2/catch.hpp>

#include "src/attitude_law.hpp"
#include "src/disturbance.hpp"
#include "src/position_law.hpp"
#include "src/so3.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;
using ftstune::test::Rng;

namespace {
PositionErrors<double> errors_from(const Vec3d& b_err, const Vec3d& v_err, const Vec3d& vd_next,
                                   double dt) {
  return {b_err, v_err, b_err + dt * v_err, vd_next};
}
}  // namespace

TEST_CASE("safe form of (47) equals the literal (55)/(47) where both are defined", "[laws]") {
  Rng rng{123};
  const Plant plant;
  for (int trial = 0; trial < 2000; ++trial) {
    DiscreteGains g;
    g.p = rng.uniform(1.05, 1.95);
    g.beta = rng.uniform(0.001, 2.0);
    g.kappa = rng.uniform(0.001, 2.0);
    const double dt = rng.uniform(0.001, 0.2);
    const double scale = std::pow(10.0, rng.uniform(-4, 1));
    const auto e = errors_from(rng.vec(scale), rng.vec(scale), rng.vec(1.0), dt);
    const Vec3d v = e.v_err + rng.vec(1.0);
    const auto safe = discrete_position_law(g, plant, e, v, dt);
    REQUIRE(safe.status == StatusCode::ok);
    const Vec3d lit = discrete_position_law_literal_v_next(g, e, dt);
    const Vec3d phi_lit = plant.m * (v + dt * plant.g * Vec3d::UnitZ() - e.vd_next - lit) / dt;  // (47)
    INFO("trial " << trial << " safe " << safe.v_err_next.transpose() << " literal " << lit.transpose());
    CHECK((safe.v_err_next - lit).norm() <= 1e-12 * std::max(lit.norm(), e.v_err.norm()));
    CHECK((safe.phi - phi_lit).norm() <= 1e-12 * phi_lit.norm());
  }
}

TEST_CASE("exactly-zero errors give finite inputs", "[laws]") {
  const Plant plant;
  const DiscreteGains g;
  const double dt = 0.01;
  const Vec3d vd(0.1, -0.2, 0.4);
  SECTION("b_err = 0 and v_err = 0: the hover force") {
    const auto out = discrete_position_law(g, plant, errors_from(Vec3d::Zero(), Vec3d::Zero(), vd, dt), vd, dt);
    CHECK(out.status == StatusCode::ok);
    CHECK(out.phi.allFinite());
    CHECK((out.phi - plant.m * plant.g * Vec3d::UnitZ()).norm() < 1e-12);
    CHECK(out.v_err_next.norm() == 0.0);
  }
  SECTION("b_err_next = 0 (c = 0)") {
    const Vec3d b(0.01, -0.02, 0.005);
    const auto e = errors_from(b, -b / dt, vd, dt);
    REQUIRE(e.b_err_next.norm() < 1e-17);
    const auto out = discrete_position_law(g, plant, e, Vec3d(vd - b / dt), dt);
    CHECK(out.status == StatusCode::ok);
    CHECK(out.phi.allFinite());
  }
  SECTION("l_k = 0 exactly (a = 0)") {
    // l = Δt ṽ + β(b̃' + b̃)/d = 0 on b̃' = B b̃ (Lemma 4.1)
    const Vec3d b(0.3, 0.1, -0.2);
    const double d = std::pow(b.dot(g.P * b), g.q());
    const double B = (d - g.beta) / (d + g.beta);
    const auto e = errors_from(b, (B - 1) * b / dt, vd, dt);
    const auto out = discrete_position_law(g, plant, e, Vec3d(vd + e.v_err), dt);
    CHECK(out.l.norm() < 1e-15);
    CHECK(out.status == StatusCode::ok);
    CHECK(out.phi.allFinite());
  }
}

TEST_CASE("the true singularity b_err = 0, v_err != 0 is reported, never NaN", "[laws]") {
  const Plant plant;
  const DiscreteGains g;
  const auto out = discrete_position_law(g, plant, errors_from(Vec3d::Zero(), Vec3d(0.1, 0, 0), Vec3d::Zero(), 0.01),
                                         Vec3d(0.1, 0, 0), 0.01);
  CHECK(out.status == StatusCode::singular);
  CHECK(out.phi.allFinite());
  // and the continuous law (91) likewise
  const ContinuousGains cg;
  const auto c = continuous_position_law(cg, plant, Vec3d::Zero().eval(), Vec3d(0.1, 0, 0), Vec3d::Zero().eval());
  CHECK(c.status == StatusCode::singular);
  CHECK(c.phi.allFinite());
}

TEST_CASE("z_K and the position law stay finite for Jets at exactly zero errors", "[laws][jet]") {
  using Jet = ceres::Jet<double, 3>;
  Vec3<Jet> s;
  for (int i = 0; i < 3; ++i) s(i) = Jet(0.0, i);
  const Vec3<Jet> z = z_K(s, Jet(1 - 1 / 1.2));
  for (int i = 0; i < 3; ++i) {
    CHECK(z(i).a == 0.0);
    CHECK(z(i).v.allFinite());
  }
  // tiny but non-zero s: derivative large but finite
  for (int i = 0; i < 3; ++i) s(i) = Jet(1e-150, i);
  const Vec3<Jet> z2 = z_K(s, Jet(1 - 1 / 1.2));
  for (int i = 0; i < 3; ++i) CHECK(z2(i).v.allFinite());

  const PlantT<Jet> plant = Plant().cast<Jet>();
  const DiscreteGainsT<Jet> g = DiscreteGains().cast<Jet>();
  PositionErrors<Jet> e;
  e.b_err = e.v_err = e.b_err_next = e.vd_next = Vec3<Jet>::Zero();
  for (int i = 0; i < 3; ++i) e.b_err(i) = e.b_err_next(i) = Jet(0.0, i);
  e.b_err_next = e.b_err;
  const auto out = discrete_position_law(g, plant, e, Vec3<Jet>::Zero().eval(), Jet(0.01));
  CHECK(out.status == StatusCode::ok);
  for (int i = 0; i < 3; ++i) {
    CHECK(ceres::isfinite(out.phi(i).a));
    CHECK(out.phi(i).v.allFinite());
  }
}

TEST_CASE("continuous translational law (91): V̇ along the closed loop is the analytic rate", "[laws]") {
  // ṽ̇ = g e3 − φ_c − v̇_d; V = ½b̃ᵀb̃ + σᵀσ/(2κ_t) ⇒ V̇ = b̃ᵀṽ + σᵀσ̇/κ_t with σ̇ = ṽ̇ + κ_t ż.
  Rng rng{5};
  const Plant plant;
  for (int trial = 0; trial < 200; ++trial) {
    ContinuousGains g;
    g.p = rng.uniform(1.1, 1.9);
    g.kt = rng.uniform(0.1, 3.0);
    const Vec3d b = rng.vec(1.0), v = rng.vec(1.0), ad = rng.vec(2.0);
    const auto out = continuous_position_law(g, plant, b, v, ad);
    const Vec3d vdot = plant.g * Vec3d::UnitZ() - out.phi / plant.m - ad;
    // ż by central differences of z along (b, v)
    auto z = [&](const Vec3d& x) { return Vec3d(x / std::pow(x.squaredNorm(), g.q())); };
    const double h = 1e-6;
    const Vec3d zdot = (z(b + h * v) - z(b - h * v)) / (2 * h);
    const Vec3d sigma_dot = vdot + g.kt * zdot;
    const double Vdot = b.dot(v) + out.sigma.dot(sigma_dot) / g.kt;
    CHECK(Vdot == Approx(out.Vdot).epsilon(1e-6));
    CHECK(out.Vdot < 0);
  }
}

TEST_CASE("continuous attitude torque (derived form) gives the analytic V̇ and the literal (90) does not", "[laws]") {
  // Jω̇ = τ + J(ω × QᵀΩ_d − QᵀΩ̇_d) − Ω × JΩ (14); Ψ̇ = ω̇ + κ_r ż_K;
  // V = ½ΨᵀJΨ + k_p<I − Q, K> ⇒ V̇ = ΨᵀJΨ̇ + k_p ωᵀ s_K.
  Rng rng{17};
  const Mat3d J = Vec3d(0.0820, 0.0845, 0.1377).asDiagonal();
  int literal_differs = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ContinuousGains g;
    g.p = rng.uniform(1.1, 1.9);
    g.kr = rng.uniform(0.01, 1.0);
    const Mat3d Q = so3_exp(rng.vec(1.5));
    const Vec3d Omega = rng.vec(2.0), Od = rng.vec(1.0), Od_dot = rng.vec(1.0);
    const auto out = continuous_attitude_law(g, J, Q, Omega, Od, Od_dot, ContinuousTorque::derived);
    REQUIRE(out.status == StatusCode::ok);
    const Vec3d Odb = Q.transpose() * Od;
    const Vec3d omega = Omega - Odb;
    const Vec3d omega_dot = J.inverse() * (out.tau + J * (omega.cross(Odb) - Q.transpose() * Od_dot) - Omega.cross(J * Omega));
    // ż_K by central differences along Q̇ = Q ω^
    auto zk = [&](const Mat3d& Qx) { return z_K(s_K(Qx, g.K), g.q()); };
    const double h = 1e-6;
    const Vec3d zdot = (zk(Q * so3_exp(Vec3d(h * omega))) - zk(Q * so3_exp(Vec3d(-h * omega)))) / (2 * h);
    const Vec3d Psi_dot = omega_dot + g.kr * zdot;
    const double Vdot = out.Psi.dot(J * Psi_dot) + g.kp * omega.dot(s_K(Q, g.K));
    CHECK(Vdot == Approx(out.Vdot).epsilon(1e-6));
    const auto lit = continuous_attitude_law(g, J, Q, Omega, Od, Od_dot, ContinuousTorque::literal);
    if ((lit.tau - out.tau).norm() > 1e-6 * out.tau.norm()) ++literal_differs;
  }
  CHECK(literal_differs > 150);  // the printed (90) is not the torque that gives this V̇
}

TEST_CASE("s_K is the gradient of the Morse function: d/dt <K, I − Q> = ωᵀ s_K (Lemma 5.2)", "[laws]") {
  Rng rng{99};
  const Vec3d K(1.5, 1.25, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3d Q = so3_exp(rng.vec(2.0));
    const Vec3d w = rng.vec(1.0);
    const double h = 1e-6;
    const double d = (morse(Mat3d(Q * so3_exp(Vec3d(h * w))), K) - morse(Mat3d(Q * so3_exp(Vec3d(-h * w))), K)) / (2 * h);
    CHECK(d == Approx(w.dot(s_K(Q, K))).margin(1e-8));
  }
  // the critical points of Remark 5.1
  for (const Vec3d& d : {Vec3d(1, 1, 1), Vec3d(1, -1, -1), Vec3d(-1, 1, -1), Vec3d(-1, -1, 1)})
    CHECK(s_K(Mat3d(d.asDiagonal()), K).norm() == 0.0);
}
