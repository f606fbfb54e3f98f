#pragma once
// The gains a [tune] section may name: the one list of tunable parameters (EnumNames
// below), what each one sets, and the rule its bounds must keep so that every value in
// between satisfies its law's rule. P, Pr, L are x·I (or P's diagonal entries); K is
// scaled as a whole (x·K keeps k1 > k2 > k3; the bound keeps k3 >= 1).

#include <optional>
#include <string>

#include "src/gains.hpp"
#include "src/names.hpp"
#include "src/problem.hpp"

namespace ftstune {

enum class Tunable {
  discrete_p, discrete_beta, discrete_kappa, discrete_kl, discrete_Gamma, discrete_kp, discrete_P,
  discrete_P_x, discrete_P_y, discrete_P_z, discrete_K_scale,
  continuous_p, continuous_kt, continuous_kr, continuous_kp, continuous_Pr, continuous_L, continuous_K_scale,
};

template <>
struct EnumNames<Tunable> {
  static constexpr std::pair<Tunable, const char*> list[] = {
      {Tunable::discrete_p, "discrete.p"},          {Tunable::discrete_beta, "discrete.beta"},
      {Tunable::discrete_kappa, "discrete.kappa"},  {Tunable::discrete_kl, "discrete.kl"},
      {Tunable::discrete_Gamma, "discrete.Gamma"},  {Tunable::discrete_kp, "discrete.kp"},
      {Tunable::discrete_P, "discrete.P"},          {Tunable::discrete_P_x, "discrete.P_x"},
      {Tunable::discrete_P_y, "discrete.P_y"},      {Tunable::discrete_P_z, "discrete.P_z"},
      {Tunable::discrete_K_scale, "discrete.K_scale"},
      {Tunable::continuous_p, "continuous.p"},      {Tunable::continuous_kt, "continuous.kt"},
      {Tunable::continuous_kr, "continuous.kr"},    {Tunable::continuous_kp, "continuous.kp"},
      {Tunable::continuous_Pr, "continuous.Pr"},    {Tunable::continuous_L, "continuous.L"},
      {Tunable::continuous_K_scale, "continuous.K_scale"}};
};

inline std::optional<Tunable> tunable_named(const std::string& name) {
  Tunable t;
  if (from_string(name, t)) return t;
  return std::nullopt;
}

/// "discrete.p, discrete.beta, ...": the names, for messages and docs.
std::string tunable_names();

/// The problem's current value of a tunable (K_scale: 1).
double tunable_value(const Problem& pb, Tunable t);

/// "" when every value in [lower, upper] keeps the law's rule, else the rule broken.
std::string check_tunable_bounds(Tunable t, double lower, double upper, const Problem& pb);

/// Writes x into the gains (K_scale scales the base problem's K).
template <class T>
void set_tunable(Tunable t, const T& x, const Problem& base, DiscreteGainsT<T>& dg, ContinuousGainsT<T>& cg) {
  switch (t) {
    case Tunable::discrete_p: dg.p = x; break;
    case Tunable::discrete_beta: dg.beta = x; break;
    case Tunable::discrete_kappa: dg.kappa = x; break;
    case Tunable::discrete_kl: dg.kl = x; break;
    case Tunable::discrete_Gamma: dg.Gamma = x; break;
    case Tunable::discrete_kp: dg.kp = x; break;
    case Tunable::discrete_P: dg.P = x * Mat3<T>::Identity(); break;
    case Tunable::discrete_P_x: dg.P(0, 0) = x; break;
    case Tunable::discrete_P_y: dg.P(1, 1) = x; break;
    case Tunable::discrete_P_z: dg.P(2, 2) = x; break;
    case Tunable::discrete_K_scale: dg.K = x * base.discrete.K.cast<T>(); break;
    case Tunable::continuous_p: cg.p = x; break;
    case Tunable::continuous_kt: cg.kt = x; break;
    case Tunable::continuous_kr: cg.kr = x; break;
    case Tunable::continuous_kp: cg.kp = x; break;
    case Tunable::continuous_Pr: cg.Pr = x * Mat3<T>::Identity(); break;
    case Tunable::continuous_L: cg.L = x * Mat3<T>::Identity(); break;
    case Tunable::continuous_K_scale: cg.K = x * base.continuous.K.cast<T>(); break;
  }
}

}  // namespace ftstune
