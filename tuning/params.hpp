#pragma once
// Tunable parameters: the optimiser's variables u ↔ gains. A parameter on a log scale
// is searched as u = log(x). Every parameterisation keeps its law's rules for all u in
// the bounds (the loader checks the bounds): P, Pr, L are x·I (or P's diagonal entries),
// K is scaled as a whole (x·K keeps k1 > k2 > k3 and the bound keeps k3 >= 1).

#include <cmath>
#include <vector>

#include "gains.hpp"
#include "problem.hpp"

namespace ftstune {

/// u (optimiser variable) → gain value.
template <class T>
T parameter_value(const TuneParameter& p, const T& u) {
  using std::exp;
  return p.log_scale ? T(exp(u)) : u;
}
inline double parameter_variable(const TuneParameter& p, double value) {
  return p.log_scale ? std::log(value) : value;
}

/// Writes the parameters' values into gains of scalar T (base gains from the problem).
template <class T>
void apply_parameters(const std::vector<TuneParameter>& params, const T* u, const Problem& pb,
                      DiscreteGainsT<T>& dg, ContinuousGainsT<T>& cg) {
  dg = pb.discrete.cast<T>();
  cg = pb.continuous.cast<T>();
  for (size_t i = 0; i < params.size(); ++i) {
    const std::string& n = params[i].name;
    const T x = parameter_value(params[i], u[i]);
    if (n == "discrete.p") dg.p = x;
    else if (n == "discrete.beta") dg.beta = x;
    else if (n == "discrete.kappa") dg.kappa = x;
    else if (n == "discrete.kl") dg.kl = x;
    else if (n == "discrete.Gamma") dg.Gamma = x;
    else if (n == "discrete.kp") dg.kp = x;
    else if (n == "discrete.P") dg.P = x * Mat3<T>::Identity();
    else if (n == "discrete.P_x") dg.P(0, 0) = x;
    else if (n == "discrete.P_y") dg.P(1, 1) = x;
    else if (n == "discrete.P_z") dg.P(2, 2) = x;
    else if (n == "discrete.K_scale") dg.K = x * pb.discrete.K.cast<T>();
    else if (n == "continuous.p") cg.p = x;
    else if (n == "continuous.kt") cg.kt = x;
    else if (n == "continuous.kr") cg.kr = x;
    else if (n == "continuous.kp") cg.kp = x;
    else if (n == "continuous.Pr") cg.Pr = x * Mat3<T>::Identity();
    else if (n == "continuous.L") cg.L = x * Mat3<T>::Identity();
    else if (n == "continuous.K_scale") cg.K = x * pb.continuous.K.cast<T>();
  }
}

/// The problem with the tuned values written into its gains (double).
inline Problem with_parameters(const Problem& pb, const std::vector<double>& u) {
  Problem out = pb;
  apply_parameters<double>(pb.tune.parameters, u.data(), pb, out.discrete, out.continuous);
  return out;
}

/// The optimiser's starting point: the problem's own values.
std::vector<double> initial_variables(const Problem& pb);

}  // namespace ftstune
