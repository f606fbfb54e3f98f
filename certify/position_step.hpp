#pragma once
// The fully actuated translational loop over one step as a certify problem.
//
// Coordinates x = (b̃_k, ṽ_k) (6). With φ_k applied exactly (coupling = fully_actuated), the
// error dynamics do not depend on the reference (docs/readings.md: v_d,k = (b_d,k+1 − b_d,k)/Δt makes
// b̃_{k+1} = b̃_k + Δt ṽ_k exact, and the plant (15) gives ṽ_{k+1} = the law's target (55)
// exactly), so b_d ≡ 0 loses nothing and no reference coordinate is needed.
//
//   V_l (46):  𝒱_k = ½ l_kᵀl_k, l_k = Δt ṽ_k + β (b̃_{k+1} + b̃_k)/(b̃_kᵀPb̃_k)^q (37).
//     reduced: Δ𝒱 = h_κ(l_kᵀl_k), h_κ(x) = ½(L(x)² − 1) x, L = (x^q − κ)/(x^q + κ), by
//              l_{k+1} = L_k l_k (49-50), exact in the fully actuated loop;
//     literal: the core's discrete_position_law, translational_step with φ_k, and the law
//              again at k+1 for l_{k+1}.
//   V_pos (35): V_k = ½ b̃_kᵀPb̃_k.
//     reduced: ΔV = Δt ṽᵀPb̃ + ½Δt² ṽᵀPṽ (b̃_{k+1} = b̃ + Δtṽ expanded: no O(1) cancellation);
//     literal: ½ b̃_{k+1}ᵀPb̃_{k+1} − V_k with b̃_{k+1} from translational_step.
// (b̃_kᵀPb̃_k)^q is singular at b̃_k = 0 with ṽ_k ≠ 0 (docs/readings.md): boxes that contain b̃ = 0
// have no enclosure of l (a domain event) and end undecided; they shrink with the depth.

#include <stdexcept>

#include "certify/centred_form.hpp"
#include "certify/certify_spec.hpp"
#include "src/gains.hpp"
#include "src/plant.hpp"
#include "src/position_law.hpp"

namespace ftstune {
namespace certify {

struct PositionStepConfig {
  DiscreteGains gains;  // p, P, β, κ
  Plant plant;          // m (literal path)
  double dt = 0.01;
  PositionLyapunov function = PositionLyapunov::V_l;
  StepForm form = StepForm::reduced;
  Condition condition = Condition::decrease;
  double rate_gamma = 0, rate_alpha = 0.5;
};

class PositionStep {
 public:
  static constexpr int kDim = 6;
  /// Throws ProblemError when dt <= 0, P is not symmetric, or p is outside (1, 2).
  explicit PositionStep(const PositionStepConfig& cfg);

  const PositionStepConfig& config() const { return cfg_; }
  PieceLayout layout() const;

  template <class T>
  void operator()(const T* x, T* g, T* V) const;

  /// Plain double through the core's law and the fully actuated plant (what a rollout does).
  void replay(const double* x, double& g, double& V) const;

  struct StepDouble {
    double dV = 0, dV_reduced = 0, V = 0, V_next = 0;
    double l_residual = 0;  // |l_{k+1} − L_k l_k| (49-50)
    bool singular = false;
  };
  StepDouble step_double(const double* x) const;

 private:
  template <class T>
  T quadP(const Vec3<T>& a, const Vec3<T>& b) const {  // aᵀPb, squares as squares when a is b
    T s(0);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        if (P_(i, j) == 0) continue;
        s = s + T(P_(i, j)) * (a(i) * b(j));
      }
    return s;
  }
  template <class T>
  T quadP(const Vec3<T>& a) const {  // aᵀPa, each a_i² as a square
    T s = T(P_(0, 0)) * (a(0) * a(0)) + T(P_(1, 1)) * (a(1) * a(1)) + T(P_(2, 2)) * (a(2) * a(2));
    if (!diagonal_)
      s = s + T(2 * P_(0, 1)) * (a(0) * a(1)) + T(2 * P_(0, 2)) * (a(0) * a(2)) + T(2 * P_(1, 2)) * (a(1) * a(2));
    return s;
  }
  template <class T>
  Vec3<T> literal_l(const DiscreteGainsT<T>& G, const PlantT<T>& plant, const Vec3<T>& b, const Vec3<T>& v,
                    Vec3<T>* b_next, Vec3<T>* v_next) const;
  PositionStepConfig cfg_;
  Mat3d P_;
  bool diagonal_ = true;
};

template <class T>
Vec3<T> PositionStep::literal_l(const DiscreteGainsT<T>& G, const PlantT<T>& plant, const Vec3<T>& b,
                                const Vec3<T>& v, Vec3<T>* b_next, Vec3<T>* v_next) const {
  // b_d ≡ 0: b = b̃, v = ṽ; the core's law, then the fully actuated plant applies φ_k
  const T dt(cfg_.dt);
  const Vec3d zero = Vec3d::Zero();
  const PositionErrors<T> e = discrete_position_errors(b, v, zero, zero, zero, dt);
  const DiscretePositionOut<T> out = discrete_position_law(G, plant, e, v, dt);
  if (b_next) translational_step(plant, dt, b, v, out.phi, Vec3<T>(Vec3<T>::Zero()), *b_next, *v_next);
  return out.l;
}

template <class T>
void PositionStep::operator()(const T* x, T* g, T* V) const {
  using ftstune::pow_q;
  const DiscreteGainsT<T> G = cfg_.gains.template cast<T>();
  const T dt(cfg_.dt);
  const T q = G.q();
  const Vec3<T> b(x[0], x[1], x[2]);
  const Vec3<T> v(x[3], x[4], x[5]);
  int p = 0;
  T Vk(0);
  if (cfg_.function == PositionLyapunov::V_l) {
    // l_k by (37), b̃ᵀPb̃ as a sum of squares
    const T d = pow_q(quadP(b), q);
    Vec3<T> l;
    for (int i = 0; i < 3; ++i) l(i) = dt * v(i) + G.beta * (T(2) * b(i) + dt * v(i)) / d;  // (37), b_d = 0
    const T xl = l(0) * l(0) + l(1) * l(1) + l(2) * l(2);
    Vk = xl / T(2);
    if (cfg_.form != StepForm::literal) g[p++] = psi_decrease(xl, q, G.kappa);  // h_κ(lᵀl)
    if (cfg_.form != StepForm::reduced) {
      const PlantT<T> plant = cfg_.plant.template cast<T>();
      Vec3<T> bn, vn;
      const Vec3<T> l0 = literal_l(G, plant, b, v, &bn, &vn);
      const Vec3<T> l1 = literal_l<T>(G, plant, bn, vn, nullptr, nullptr);
      g[p++] = (l1.squaredNorm() - l0.squaredNorm()) / T(2);
    }
  } else {
    Vk = quadP(b) / T(2);
    if (cfg_.form != StepForm::literal) g[p++] = dt * quadP(v, b) + dt * dt * quadP(v) / T(2);
    if (cfg_.form != StepForm::reduced) {
      const PlantT<T> plant = cfg_.plant.template cast<T>();
      Vec3<T> bn, vn;
      (void)literal_l(G, plant, b, v, &bn, &vn);
      g[p++] = bn.dot(G.P * bn) / T(2) - b.dot(G.P * b) / T(2);
    }
  }
  V[0] = Vk;
  if (cfg_.condition == Condition::rate) g[p++] = T(cfg_.rate_gamma) * pow_q(Vk, T(cfg_.rate_alpha));
}

}  // namespace certify
}  // namespace ftstune
