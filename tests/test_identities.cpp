// The exact discrete identities of the laws along closed-loop rollouts:
//   fully actuated translational loop: l_{k+1} = L_k l_k (49-50),
//     𝒱_{k+1} − 𝒱_k = −λ_k 𝒱_k^{1/p} (52-53);
//   on l = 0: b̃_{k+1} = B(b̃_k) b̃_k (38), V_{k+1} − V_k = −γ_k V_k^{1/p} (43-44);
//   attitude loop: ψ_{k+1} = Φ_k ψ_k (68).
// Tested in error coordinates (hover reference at the origin, so b̃ = b exactly) and on
// the paper's helix while the errors are not tiny (docs/verification.md).
#include <catch2/catch.hpp>
#include <limits>

#include "src/rollout.hpp"

using namespace ftstune;

namespace {
Problem hover_at_origin(const Vec3d& b0, const Vec3d& v0) {
  Problem pb;
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.reference.point = Vec3d::Zero();
  pb.scenario.b0 = b0;
  pb.scenario.v0 = v0;
  pb.scenario.dt = 0.01;
  pb.scenario.tf = 2.0;
  pb.options.coupling = Coupling::fully_actuated;
  pb.discrete.kl = 0.5;
  return pb;
}

/// Residuals are measured relative to the size of the terms l is computed from:
/// l = Δt ṽ + β(b̃' + b̃)/d is a difference of terms of size |Δt ṽ_k|, and Δt ṽ_{k+1}
/// comes out of v_{k+1} = v_k + Δt g e3 − Δt φ/m, which cancels a force of ~m g and so
/// carries rounding of ε Δt (|v_{k+1}| + 2 Δt g).
void check_l_identities(const Problem& pb, double l_floor) {
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  REQUIRE(res.status == StatusCode::ok);
  const double q = pb.discrete.q(), kappa = pb.discrete.kappa, p = pb.discrete.p;
  int checked = 0;
  double worst_l = 0, worst_V = 0;
  for (long k = 0; k + 1 < res.rows; ++k) {
    const Vec3d& l = ws.rows[k].l;
    if (l.norm() < l_floor) continue;
    const Vec3d dt_verr = (ws.rows[k + 1].b - ws.rows[k + 1].bd) - (ws.rows[k].b - ws.rows[k].bd);
    const double dt = pb.scenario.dt;
    const double scale = std::max({l.norm(), dt_verr.norm(),
                                   dt * (ws.rows[k + 1].v.norm() + 2 * dt * pb.plant.g)});
    const double a = std::pow(l.squaredNorm(), q);
    const double L = (a - kappa) / (a + kappa);  // (50)
    worst_l = std::max(worst_l, (ws.rows[k + 1].l - L * l).norm() / scale);
    const double V = ws.rows[k].V_l;
    const double lambda = 4 * kappa * std::pow(2.0, q) * std::pow(V, 2 * q) /
                          std::pow(std::pow(2 * V, q) + kappa, 2);  // (53)
    const double dV = ws.rows[k + 1].V_l - V;
    worst_V = std::max(worst_V, std::fabs(dV + lambda * std::pow(V, 1 / p)) / (scale * scale));  // (52)
    ++checked;
  }
  INFO("checked " << checked << " steps; worst relative residual of l: " << worst_l << ", of dV_l: " << worst_V);
  CHECK(checked > 10);
  CHECK(worst_l <= 1e-12);
  CHECK(worst_V <= 1e-12);
}
}  // namespace

TEST_CASE("fully actuated translational loop: l_{k+1} = L_k l_k and dV_l = -lambda V_l^{1/p}, error coordinates", "[identities]") {
  for (double p : {1.1, 1.2, 1.5, 1.9}) {
    Problem pb = hover_at_origin(Vec3d(1.0, -0.5, 0.3), Vec3d(0.2, 0.1, -0.4));
    pb.discrete.p = p;
    INFO("p = " << p);
    check_l_identities(pb, 1e-9);
  }
}

TEST_CASE("fully actuated translational loop on the paper's helix: the same identities while errors are not tiny", "[identities]") {
  Problem pb;  // section 8 defaults
  pb.options.coupling = Coupling::fully_actuated;
  pb.scenario.tf = 2.0;
  check_l_identities(pb, 1e-4);
}

TEST_CASE("on l = 0: b_{k+1} = B(b_k) b_k and dV = -gamma V^{1/p} (Lemma 4.1)", "[identities]") {
  for (double p : {1.2, 1.6}) {
    Problem pb0 = hover_at_origin(Vec3d(0.8, 0.4, -0.6), Vec3d::Zero());
    pb0.discrete.p = p;
    const DiscreteGains& g = pb0.discrete;
    const double dt = pb0.scenario.dt;
    const Vec3d b0 = pb0.scenario.b0;
    const double d = std::pow(b0.dot(g.P * b0), g.q());
    const double B0 = (d - g.beta) / (d + g.beta);  // (38)
    Problem pb = hover_at_origin(b0, (B0 - 1) * b0 / dt);  // puts the state on l = 0
    pb.discrete.p = p;
    RolloutWorkspace<double> ws;
    ws.prepare(pb);
    const RolloutResult res = rollout(pb, Scheme::discrete, ws);
    REQUIRE(res.status == StatusCode::ok);
    REQUIRE(ws.rows[0].l.norm() < 1e-15);
    int checked = 0;
    double worst_b = 0, worst_V = 0;
    for (long k = 0; k + 1 < res.rows; ++k) {
      const Vec3d b = ws.rows[k].b;
      if (b.norm() < 1e-4) break;  // below, the rounding left in l (~ε) dominates b̃
      const double x = b.dot(g.P * b), dk = std::pow(x, g.q());
      const double B = (dk - g.beta) / (dk + g.beta);
      worst_b = std::max(worst_b, (ws.rows[k + 1].b - B * b).norm() / b.norm());
      const double V = ws.rows[k].V_pos;
      const double gamma = 4 * g.beta * std::pow(2.0, g.q()) * std::pow(V, 2 * g.q()) /
                           std::pow(std::pow(2 * V, g.q()) + g.beta, 2);  // (44)
      worst_V = std::max(worst_V, std::fabs(ws.rows[k + 1].V_pos - V + gamma * std::pow(V, 1 / g.p)) / V);
      ++checked;
    }
    INFO("p = " << p << ": checked " << checked << " steps, worst " << worst_b << " (b), " << worst_V << " (V)");
    CHECK(checked > 20);
    CHECK(worst_b <= 1e-12);
    CHECK(worst_V <= 1e-12);
  }
}

TEST_CASE("attitude loop: psi_{k+1} = Phi_k psi_k along predictive rollouts, both couplings", "[identities]") {
  for (Coupling coupling : {Coupling::fully_actuated, Coupling::underactuated}) {
    for (double kl : {0.01, 0.5, 1.0}) {
      Problem pb;
      pb.options.coupling = coupling;
      pb.discrete.kl = kl;
      pb.scenario.tf = 2.0;
      pb.scenario.Omega0 = Vec3d(0.5, -0.3, 0.2);
      RolloutWorkspace<double> ws;
      ws.prepare(pb);
      const RolloutResult res = rollout(pb, Scheme::discrete, ws);
      REQUIRE(res.status == StatusCode::ok);
      // ψ = Ω − QᵀΩ_d + k_l z_K is a difference of O(|Ω|) terms: its rounding is
      // ~ε(|Ω| + |Ω_d|) in absolute terms, so the relative test applies while |ψ| ≥ 1e-3.
      int checked = 0;
      double worst = 0, worst_abs = 0;
      for (long k = 0; k + 1 < res.rows; ++k) {
        const auto& r = ws.rows[k];
        const double residual = (ws.rows[k + 1].psi - r.Phi * r.psi).norm();
        const double scale = r.Omega.norm() + r.Omegad.norm() + ws.rows[k + 1].Omega.norm() +
                             ws.rows[k + 1].Omegad.norm();
        worst_abs = std::max(worst_abs, residual / (std::numeric_limits<double>::epsilon() * scale));
        if (r.psi.norm() < 1e-3) continue;
        worst = std::max(worst, residual / r.psi.norm());
        ++checked;
      }
      INFO(to_string(coupling) << ", kl = " << kl << ": checked " << checked << ", worst relative residual "
                               << worst << ", worst residual in eps (|Omega| + |Omega_d|): " << worst_abs);
      CHECK(checked >= 3);
      CHECK(worst <= 1e-12);
      CHECK(worst_abs <= 64);
    }
  }
}

TEST_CASE("the lagged desired attitude breaks psi_{k+1} = Phi_k psi_k (why it is not the default)", "[identities]") {
  Problem pb;
  pb.options.desired_attitude = DesiredAttitudeMode::lagged;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 1.0;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  REQUIRE(rollout(pb, Scheme::discrete, ws).status == StatusCode::ok);
  double worst = 0;
  for (long k = 1; k + 1 < ws.steps; ++k) {
    const auto& r = ws.rows[k];
    if (r.psi.norm() > 1e-6) worst = std::max(worst, (ws.rows[k + 1].psi - r.Phi * r.psi).norm() / r.psi.norm());
  }
  CHECK(worst > 1e-6);
}
