#pragma once
// Plant parameters and the gains of both schemes. Plain structs, templated on
// the scalar only so that tuning can differentiate a rollout with respect to
// them (ceres::Jet); the toolkit stores and validates them as double.

#include "src/numeric.hpp"
#include "src/so3.hpp"

namespace ftstune {

/// Rigid body: mass m (kg), gravity g (m/s², along +e3, e3 points down), inertia J (kg m²).
template <class T = double>
struct PlantT {
  T m = T(4);
  T g = T(9.81);
  Mat3<T> J = Vec3<T>(T(0.0820), T(0.0845), T(0.1377)).asDiagonal();

  template <class U>
  PlantT<U> cast() const {
    return {U(m), U(g), J.template cast<U>()};
  }
};

/// Gains of the discrete FTS scheme, sections 4-5.
template <class T = double>
struct DiscreteGainsT {
  T p = T(1.2);                      // FTS exponent, 1 < p < 2
  Mat3<T> P = T(4) * Mat3<T>::Identity();  // eq (35), SPD
  T beta = T(0.01);                  // eq (37), > 0
  T kappa = T(0.009);                // eq (50), > 0
  T kl = T(0.01);                    // eq (63), 0 < kl <= 1
  T Gamma = T(0.1);                  // eq (69), > 0
  Vec3<T> K = Vec3<T>(T(1.5), T(1.25), T(1.0));  // Lemma 5.2, k1 > k2 > k3 >= 1
  T kp = T(1.5);                     // eq (66), > 1 (scores V_att; not in the law)

  T q() const { return T(1) - T(1) / p; }

  template <class U>
  DiscreteGainsT<U> cast() const {
    return {U(p), P.template cast<U>(), U(beta), U(kappa), U(kl), U(Gamma),
            K.template cast<U>(), U(kp)};
  }
};

/// Gains of the continuous FTS scheme, section 7 (eqs 90-95).
template <class T = double>
struct ContinuousGainsT {
  T p = T(1.2);
  Mat3<T> Pr = T(5) * Mat3<T>::Identity();   // eq (91), SPD
  T kt = T(0.8);                             // κ_t, eq (91)
  Mat3<T> L = T(3.5) * Mat3<T>::Identity();  // L_Ψ, eq (90), L − J ⪰ 0
  T kp = T(4.5);                             // eq (90), > 1
  T kr = T(0.04);                            // κ_r, eq (92)
  Vec3<T> K = Vec3<T>(T(1.5), T(1.25), T(1.0));

  T q() const { return T(1) - T(1) / p; }

  template <class U>
  ContinuousGainsT<U> cast() const {
    return {U(p), Pr.template cast<U>(), U(kt), L.template cast<U>(), U(kp), U(kr),
            K.template cast<U>()};
  }
};

using Plant = PlantT<double>;
using DiscreteGains = DiscreteGainsT<double>;
using ContinuousGains = ContinuousGainsT<double>;

}  // namespace ftstune
