// The exact discrete identities of the laws along closed-loop rollouts:
//   fully actuated translational loop: l_{k+1} = L_k l_k (49-50),
//     𝒱_{k+1} − 𝒱_k = −λ_k 𝒱_k^{1/p} (52-53);
//   on l = 0: b̃_{k+1} = B(b̃_k) b̃_k (38), V_{k+1} − V_k = −γ_k V_k^{1/p} (43-44);
//   attitude loop: ψ_{k+1} = Φ_k ψ_k (68).
// Tested in error coordinates (hover reference at the origin, so b̃ = b exactly) and on
// the paper's helix while the errors are not tiny (docs/verification.md).
// Independent side: l_k, L_k, λ_k, B, γ_k, ψ_k and Φ_k are computed here from the recorded state
// and reference by the test's own formulas (tests/paper_oracle.hpp for l_k, ψ_k and Φ_k), not
// read from the columns the law recorded; the recorded columns are checked against them too.
#include <catch2/catch.hpp>
#include <limits>

#include "src/rollout.hpp"
#include "tests/oracle_convert.hpp"

using namespace ftstune;
using test::to_e;
using test::to_o;

namespace {
/// l_k of eq (37) from the state of row k and the reference b_d at t_k, t_k+1 (rows k, k+1).
Vec3d l_from_state(const Problem& pb, const StepRecord<double>& r, const StepRecord<double>& r1) {
  const double dt = pb.scenario.dt;
  // (37) needs b_d,k and b_d,k+1 only: the third sample (for v_d,k+1) is not read
  const oracle::PositionErrors e =
      oracle::position_errors(to_o(r.b), to_o(r.v), to_o(r.bd), to_o(r1.bd), to_o(r1.bd), dt);
  return to_e(oracle::l_k(to_o(pb.discrete), e, dt));
}

struct Psi {
  Vec3d psi;
  double Phi;
};
/// ψ_k (63) and Φ_k (69) from row k's R, Ω and its desired attitude R_d,k and rate Ω_d,k.
Psi psi_from_state(const Problem& pb, const StepRecord<double>& r) {
  const oracle::DiscreteGains g = to_o(pb.discrete);
  const oracle::M3 Q = oracle::transpose(to_o(r.Rd)) * to_o(r.R);
  const oracle::V3 omega = to_o(r.Omega) - oracle::transpose(Q) * to_o(r.Omegad);
  const oracle::V3 psi = omega + g.kl * oracle::z_K(Q, g.K, g.q());
  const oracle::Real a = std::pow(oracle::dot(psi, to_o(pb.plant.J) * psi), g.q());
  return {to_e(psi), double((a - g.Gamma) / (a + g.Gamma))};
}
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
  double worst_l = 0, worst_V = 0, worst_recorded = 0;
  for (long k = 0; k + 2 < res.rows; ++k) {
    const Vec3d l = l_from_state(pb, ws.rows[k], ws.rows[k + 1]);
    const Vec3d l1 = l_from_state(pb, ws.rows[k + 1], ws.rows[k + 2]);
    if (l.norm() < l_floor) continue;
    const Vec3d dt_verr = (ws.rows[k + 1].b - ws.rows[k + 1].bd) - (ws.rows[k].b - ws.rows[k].bd);
    const double dt = pb.scenario.dt;
    const double scale = std::max({l.norm(), dt_verr.norm(),
                                   dt * (ws.rows[k + 1].v.norm() + 2 * dt * pb.plant.g)});
    const double a = std::pow(l.squaredNorm(), q);
    const double L = (a - kappa) / (a + kappa);  // (50)
    worst_l = std::max(worst_l, (l1 - L * l).norm() / scale);
    worst_recorded = std::max(worst_recorded, (ws.rows[k].l - l).norm() / scale);
    const double V = l.squaredNorm() / 2;  // (46)
    const double lambda = 4 * kappa * std::pow(2.0, q) * std::pow(V, 2 * q) /
                          std::pow(std::pow(2 * V, q) + kappa, 2);  // (53)
    const double dV = l1.squaredNorm() / 2 - V;
    worst_V = std::max(worst_V, std::fabs(dV + lambda * std::pow(V, 1 / p)) / (scale * scale));  // (52)
    ++checked;
  }
  INFO("checked " << checked << " steps; worst relative residual of l: " << worst_l << ", of dV_l: " << worst_V
                   << "; recorded l_k against (37): " << worst_recorded);
  CHECK(checked > 10);
  CHECK(worst_l <= 1e-12);
  CHECK(worst_V <= 1e-12);
  CHECK(worst_recorded <= 1e-13);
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
      const double V = b.dot(g.P * b) / 2;  // (35)
      const Vec3d b1 = ws.rows[k + 1].b;
      const double gamma = 4 * g.beta * std::pow(2.0, g.q()) * std::pow(V, 2 * g.q()) /
                           std::pow(std::pow(2 * V, g.q()) + g.beta, 2);  // (44)
      worst_V = std::max(worst_V, std::fabs(b1.dot(g.P * b1) / 2 - V + gamma * std::pow(V, 1 / g.p)) / V);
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
      double worst = 0, worst_abs = 0, worst_recorded = 0, worst_Phi = 0;
      for (long k = 0; k + 1 < res.rows; ++k) {
        const auto& r = ws.rows[k];
        const Psi now = psi_from_state(pb, r), next = psi_from_state(pb, ws.rows[k + 1]);
        const double residual = (next.psi - now.Phi * now.psi).norm();
        const double scale = r.Omega.norm() + r.Omegad.norm() + ws.rows[k + 1].Omega.norm() +
                             ws.rows[k + 1].Omegad.norm();
        worst_abs = std::max(worst_abs, residual / (std::numeric_limits<double>::epsilon() * scale));
        worst_recorded = std::max(worst_recorded, (r.psi - now.psi).norm() / (std::numeric_limits<double>::epsilon() * scale));
        if (now.psi.norm() < 1e-3) continue;
        worst_Phi = std::max(worst_Phi, std::fabs(r.Phi - now.Phi));
        worst = std::max(worst, residual / now.psi.norm());
        ++checked;
      }
      INFO(to_string(coupling) << ", kl = " << kl << ": checked " << checked << ", worst relative residual "
                               << worst << ", worst residual in eps (|Omega| + |Omega_d|): " << worst_abs
                               << "; recorded psi against (63), in eps (|Omega| + |Omega_d|): " << worst_recorded
                               << ", recorded Phi against (69) while |psi| >= 1e-3: " << worst_Phi);
      CHECK(checked >= 3);
      CHECK(worst <= 1e-12);
      CHECK(worst_abs <= 64);
      CHECK(worst_recorded <= 64);
      CHECK(worst_Phi <= 1e-12);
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
