#pragma once
// ftstune tune: the tuning problem of a problem file ([tune]) minimised with NLopt (any
// derivative-free algorithm by name) or Ceres (least squares over the trajectory, with
// autodiff through the rollout or numeric differentiation).

#include <string>
#include <vector>

#include "cost.hpp"
#include "optimize.hpp"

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
  OptimizeResult opt;                        // the optimiser's own summary and history
  Problem tuned;                             // the problem with the tuned gains
};

/// Throws std::invalid_argument for a bad optimiser name or a problem without [tune].
TuneResult run_tune(const Problem& pb, const TuneSettings& settings);

/// Ceres only: the least-squares cost ½Σr² and its gradient at u, by autodiff through the
/// rollout (false where the rollout fails). Exposed for the gradient test.
bool least_squares_cost_gradient(const Problem& pb, const std::vector<double>& u, double& cost,
                                 std::vector<double>& gradient);
bool least_squares_cost(const Problem& pb, const std::vector<double>& u, double& cost);

}  // namespace ftstune
