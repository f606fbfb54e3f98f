#pragma once
// ftstune tune: the tuning problem of a problem file ([tune]) minimised with NLopt (any
// derivative-free algorithm by name) or Ceres (least squares over the trajectory, with
// autodiff through the rollout or numeric differentiation).

#include <string>
#include <vector>

#include "src/optimize.hpp"
#include "tuning/cost.hpp"
#include "tuning/tune_spec.hpp"

namespace ftstune {

struct TuneSettings {
  std::string optimizer = "nlopt:LN_SBPLX";  // nlopt:NAME | ceres | ceres:numeric
  OptimizeSettings opt;
  int threads = 1;
};

struct TuneResult {
  std::vector<double> u0, u;                 // optimiser variables before / after
  CostBreakdown before, after;               // aggregated cost (the tuner's cost terms)
  std::vector<CostBreakdown> before_scenarios, after_scenarios;
  OptimizeResult opt;                        // the optimiser's own result and history
  Problem tuned;                             // the problem with the tuned gains
  TuneSpec tuned_spec;                       // the [tune] that reloads with it (K_scale bounds rescaled)
};

/// Throws std::invalid_argument for a bad optimiser name.
TuneResult run_tune(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings);

/// The default tuning of the report when a problem has none: the discrete scheme's k_l, Γ,
/// β, κ on log scales (bounds around the problem's values), weighting position 1,
/// attitude 0.1, terminal 100 and actuator 1000 with a 9.5 N m torque margin.
TuneSpec default_discrete_tuning(const Problem& pb);

/// Ceres only: the least-squares cost ½Σr² and its gradient at u, by autodiff through the
/// rollout (false where the rollout fails). Exposed for the gradient test.
bool least_squares_cost_gradient(const Problem& pb, const TuneSpec& spec, const std::vector<double>& u, double& cost,
                                 std::vector<double>& gradient);
bool least_squares_cost(const Problem& pb, const TuneSpec& spec, const std::vector<double>& u, double& cost);

}  // namespace ftstune
