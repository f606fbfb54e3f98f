// The continuous FTS law inside the CVODE plant's right-hand side (src/cvode_continuous.hpp).

#include "src/cvode_continuous.hpp"

#include <cmath>

#include "src/taylor2.hpp"

namespace ftstune::cvode_detail {

namespace {

/// Derivative of a disturbance in time (sinusoidal only; the others are piecewise constant).
Vec3d disturbance_rate(const Disturbance& d, double t) {
  if (d.kind == DisturbanceKind::sinusoidal) return d.vector * d.omega * std::cos(d.omega * t + d.phase);
  return Vec3d::Zero();
}

/// x(s) = x0 + x1 s + x2 s²/2 componentwise.
Vec3<Taylor2> taylor2(const Vec3d& x0, const Vec3d& x1, const Vec3d& x2) {
  return Vec3<Taylor2>(Taylor2(x0(0), x1(0), x2(0)), Taylor2(x0(1), x1(1), x2(1)), Taylor2(x0(2), x1(2), x2(2)));
}

/// b1c(t) = [cos ψ_d, sin ψ_d, 0] with its first two time derivatives (or the fixed heading).
Vec3<Taylor2> heading_taylor2(const ReferenceSample& r, const Vec3d& fixed) {
  if (!r.has_yaw) return fixed.cast<Taylor2>();
  const double c = std::cos(r.yaw), s = std::sin(r.yaw), w = r.yaw_rate, wd = r.yaw_acc;
  return Vec3<Taylor2>(Taylor2(c, -s * w, -c * w * w - s * wd), Taylor2(s, c * w, -s * w * w + c * wd), Taylor2(0.0));
}

}  // namespace

/// The continuous FTS law at (t, x): φ_c (91), the desired attitude it generates with
/// its exact Ω_d and Ω̇_d (hyper-dual arithmetic through φ_c(t) along the closed loop),
/// and τ_c (90).
ContinuousEval continuous_law(const Problem& pb, double t, const RigidBodyState<double>& x, long k) {
  ContinuousEval e;
  e.status = Status::failure(StatusCode::singular, "");  // until every part is defined
  const Plant& plant = pb.plant;
  const ContinuousGains& cg = pb.continuous;
  const ReferenceSample r = pb.scenario.reference.at(t);
  const Vec3d b_err = x.b - r.b, v_err = x.v - r.v;
  e.pos = continuous_position_law(cg, plant, b_err, v_err, r.a);
  if (!e.pos.status.ok()) {
    e.status = e.pos.status;
    return e;
  }
  e.phi = e.pos.phi;
  const Vec3d e3 = Vec3d::UnitZ();
  const bool under = pb.options.coupling == Coupling::underactuated;
  const double f = thrust_magnitude(e.phi, x.R, pb.options.thrust);
  e.applied = under ? Vec3d(f * x.R.col(2)) : e.phi;
  const Vec3d fd = pb.disturbance.force.at(t, k);
  const Vec3d v_err_dot = plant.g * e3 - (e.applied + fd) / plant.m - r.a;
  // first pass: φ̇ (second derivatives of the inputs are not known yet; set to 0)
  const PlantT<Taylor2> p2 = plant.cast<Taylor2>();
  const ContinuousGainsT<Taylor2> g2 = cg.cast<Taylor2>();
  const Vec3d zero = Vec3d::Zero();
  const auto o1 = continuous_position_law(g2, p2, taylor2(b_err, v_err, zero), taylor2(v_err, v_err_dot, zero),
                                          taylor2(r.a, r.j, zero));
  Vec3d phi_dot;
  for (int i = 0; i < 3; ++i) phi_dot(i) = o1.phi(i).d;
  Vec3d applied_dot = phi_dot;
  if (under) {
    const Vec3d Re3_dot = x.R * x.Omega.cross(e3);
    const double f_dot = pb.options.thrust == ThrustMode::norm ? e.phi.dot(phi_dot) / e.phi.norm()
                                                                : phi_dot.dot(x.R.col(2)) + e.phi.dot(Re3_dot);
    applied_dot = f_dot * x.R.col(2) + f * Re3_dot;
  }
  const Vec3d v_err_ddot = -(applied_dot + disturbance_rate(pb.disturbance.force, t)) / plant.m - r.j;
  // second pass: φ, φ̇, φ̈ → R_d, Ṙ_d, R̈_d
  const auto o2 = continuous_position_law(g2, p2, taylor2(b_err, v_err, v_err_dot),
                                          taylor2(v_err, v_err_dot, v_err_ddot), taylor2(r.a, r.j, r.s));
  const DesiredAttitude<Taylor2> d2 = desired_attitude(o2.phi, heading_taylor2(r, pb.options.heading));
  if (!d2.status.ok()) {
    e.status = d2.status;
    return e;
  }
  Mat3d Rd_dot, Rd_ddot;
  for (int i = 0; i < 9; ++i) {
    e.Rd(i) = d2.Rd(i).v;
    Rd_dot(i) = d2.Rd(i).d;
    Rd_ddot(i) = d2.Rd(i).dd;
  }
  e.Omegad = vee(e.Rd.transpose() * Rd_dot);        // Ω_d^ = R_dᵀṘ_d
  e.Omegad_dot = vee(e.Rd.transpose() * Rd_ddot);   // skew part of Ṙ_dᵀṘ_d + R_dᵀR̈_d
  const Mat3d Q = e.Rd.transpose() * x.R;
  e.att = continuous_attitude_law(cg, plant.J, Q, x.Omega, e.Omegad, e.Omegad_dot, pb.options.continuous_torque);
  if (!e.att.status.ok()) {
    e.status = e.att.status;
    return e;
  }
  e.tau = e.att.tau;
  e.V = e.pos.V_ct + e.att.V_psi + e.att.V_morse;
  e.Vdot = e.pos.Vdot + e.att.Vdot;
  e.status = Status{};
  return e;
}

}  // namespace ftstune::cvode_detail
