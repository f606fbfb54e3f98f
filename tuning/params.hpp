#pragma once
// The optimiser's variables u ↔ gains. A parameter on a log scale is searched as
// u = log(x); every value in the bounds keeps its law's rule (the loader checks the
// bounds, tuning/tunables.hpp).

#include <cmath>
#include <vector>

#include "src/gains.hpp"
#include "src/problem.hpp"
#include "tuning/tunables.hpp"
#include "tuning/tune_spec.hpp"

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
  for (size_t i = 0; i < params.size(); ++i)
    if (const auto t = tunable_named(params[i].name)) set_tunable(*t, parameter_value(params[i], u[i]), pb, dg, cg);
}

/// The problem with the tuned values written into its gains (double).
inline Problem with_parameters(const Problem& pb, const TuneSpec& spec, const std::vector<double>& u) {
  Problem out = pb;
  apply_parameters<double>(spec.parameters, u.data(), pb, out.discrete, out.continuous);
  return out;
}

/// The optimiser's starting point: the problem's own values.
inline std::vector<double> initial_variables(const Problem& pb, const TuneSpec& spec) {
  std::vector<double> u;
  for (const TuneParameter& p : spec.parameters)
    u.push_back(parameter_variable(p, tunable_value(pb, *tunable_named(p.name))));
  return u;
}

}  // namespace ftstune
