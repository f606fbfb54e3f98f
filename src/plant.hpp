#pragma once
// The discrete plant of eq (15), LGVI form, for the full state:
//   b_{k+1}   = b_k + Δt v_k
//   m v_{k+1} = m v_k + Δt m g e3 − φ̄_k − φ̄D_k
//   R_{k+1}   = R_k F_k,   F_k = exp(Δt Ω_k^)
//   J Ω_{k+1} = F_kᵀ J Ω_k + u_k + uD_k
// The underactuated plant applies φ̄_k = Δt f_k R_k e3; the fully actuated
// (diagnostic) plant applies φ̄_k = Δt φ_k.

#include "src/gains.hpp"
#include "src/so3.hpp"

namespace ftstune {

template <class T>
struct RigidBodyState {
  Vec3<T> b;      // inertial position (m)
  Vec3<T> v;      // inertial velocity (m/s)
  Mat3<T> R;      // body → inertial
  Vec3<T> Omega;  // body angular velocity (rad/s)
};

/// Translational update of (15) given the applied force vector (N, inertial), no disturbance
/// apart from `force_dist` (N): shared by the plant and by the predictive desired attitude.
template <class T>
void translational_step(const PlantT<T>& plant, const T& dt, const Vec3<T>& b, const Vec3<T>& v,
                        const Vec3<T>& applied_force, const Vec3<T>& force_dist, Vec3<T>& b_next,
                        Vec3<T>& v_next) {
  const Vec3<T> e3(T(0), T(0), T(1));
  b_next = b + dt * v;
  v_next = v + dt * plant.g * e3 - dt * (applied_force + force_dist) / plant.m;
}

/// One step of (15) with R_{k+1} = R_k F_k formed by the caller (`R_next`: the controller's
/// prediction forms the same product). `F` is exp(Δt Ω_k^), `tau` the torque (u_k = Δt τ_k),
/// `J_inv` the precomputed J⁻¹.
template <class T>
RigidBodyState<T> lgvi_step(const PlantT<T>& plant, const Mat3<T>& J_inv, const T& dt,
                            const RigidBodyState<T>& x, const Mat3<T>& F, const Mat3<T>& R_next,
                            const Vec3<T>& applied_force, const Vec3<T>& tau,
                            const Vec3<T>& force_dist, const Vec3<T>& torque_dist) {
  RigidBodyState<T> n;
  translational_step(plant, dt, x.b, x.v, applied_force, force_dist, n.b, n.v);
  n.R = R_next;
  n.Omega = J_inv * (F.transpose() * (plant.J * x.Omega) + dt * (tau + torque_dist));
  return n;
}

/// One step of (15). `F` is exp(Δt Ω_k^), `tau` the torque (u_k = Δt τ_k),
/// `J_inv` the precomputed J⁻¹.
template <class T>
RigidBodyState<T> lgvi_step(const PlantT<T>& plant, const Mat3<T>& J_inv, const T& dt,
                            const RigidBodyState<T>& x, const Mat3<T>& F,
                            const Vec3<T>& applied_force, const Vec3<T>& tau,
                            const Vec3<T>& force_dist, const Vec3<T>& torque_dist) {
  return lgvi_step(plant, J_inv, dt, x, F, Mat3<T>(x.R * F), applied_force, tau, force_dist, torque_dist);
}

}  // namespace ftstune
