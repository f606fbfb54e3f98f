#include "tuning/tunables.hpp"

#include <Eigen/Eigenvalues>

#include "src/schema.hpp"

namespace ftstune {

std::string tunable_names() {
  std::string s;
  for (const auto& [t, name] : EnumNames<Tunable>::list) s += (s.empty() ? "" : ", ") + std::string(name);
  return s;
}

double tunable_value(const Problem& pb, Tunable t) {
  const DiscreteGains& d = pb.discrete;
  const ContinuousGains& c = pb.continuous;
  switch (t) {
    case Tunable::discrete_p: return d.p;
    case Tunable::discrete_beta: return d.beta;
    case Tunable::discrete_kappa: return d.kappa;
    case Tunable::discrete_kl: return d.kl;
    case Tunable::discrete_Gamma: return d.Gamma;
    case Tunable::discrete_kp: return d.kp;
    case Tunable::discrete_P: return d.P(0, 0);
    case Tunable::discrete_P_x: return d.P(0, 0);
    case Tunable::discrete_P_y: return d.P(1, 1);
    case Tunable::discrete_P_z: return d.P(2, 2);
    case Tunable::discrete_K_scale: return 1.0;
    case Tunable::continuous_p: return c.p;
    case Tunable::continuous_kt: return c.kt;
    case Tunable::continuous_kr: return c.kr;
    case Tunable::continuous_kp: return c.kp;
    case Tunable::continuous_Pr: return c.Pr(0, 0);
    case Tunable::continuous_L: return c.L(0, 0);
    case Tunable::continuous_K_scale: return 1.0;
  }
  return 1.0;
}

std::string check_tunable_bounds(Tunable t, double lower, double upper, const Problem& pb) {
  switch (t) {
    case Tunable::discrete_p:
    case Tunable::continuous_p:
      return lower > 1 && upper < 2 ? "" : "bounds of p must lie inside (1, 2)";
    case Tunable::discrete_kl: return lower > 0 && upper <= 1 ? "" : "bounds of kl must lie in (0, 1]";
    case Tunable::discrete_kp:
    case Tunable::continuous_kp: return lower > 1 ? "" : "kp must stay > 1";
    case Tunable::continuous_L: {
      const double jmax = Eigen::SelfAdjointEigenSolver<Mat3d>(pb.plant.J).eigenvalues()(2);
      if (lower < jmax)
        return "L = x I needs x >= the largest eigenvalue of J (" + short_number(jmax) +
               ") so that L - J stays positive semidefinite";
      return "";
    }
    case Tunable::discrete_K_scale:
    case Tunable::continuous_K_scale: {
      const double k3 = t == Tunable::discrete_K_scale ? pb.discrete.K(2) : pb.continuous.K(2);
      if (!(lower > 0)) return "must be > 0";
      return lower * k3 >= 1 ? "" : "K_scale * k3 must stay >= 1 (k3 = " + short_number(k3) + ")";
    }
    default: return lower > 0 ? "" : "must be > 0";
  }
}

}  // namespace ftstune
