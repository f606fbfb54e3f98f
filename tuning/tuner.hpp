#pragma once
// ftstune tune: the tuning problem of a problem file ([tune]) minimised with NLopt (any
// derivative-free algorithm by name) or Ceres (least squares over the trajectory, with
// autodiff through the rollout or numeric differentiation).

#include <optional>
#include <string>
#include <vector>

#include "campaign/settings.hpp"
#include "src/optimize.hpp"
#include "tuning/cost.hpp"
#include "tuning/requirements.hpp"
#include "tuning/tune_spec.hpp"

namespace ftstune {

struct TuneSettings {
  std::string optimizer = "nlopt:LN_SBPLX";  // nlopt:NAME | ceres | ceres:numeric
  OptimizeSettings opt;                      // opt.max_evals: per start
  int threads = 1;
  int multistart = 1;  // starts: the problem's values, then seeded points of the box; the best is kept
  std::optional<campaign::CampaignSettings> population;  // [campaign]: for failure_probability_upper
  /// On SIGINT/SIGTERM: return the best point evaluated so far (TuneResult::interrupted set)
  /// instead of throwing Interrupted (the command line writes it marked incomplete).
  bool keep_best_on_interrupt = false;
};

struct TuneResult {
  std::vector<double> u0, u;                 // optimiser variables before / after
  CostBreakdown before, after;               // aggregated cost (the tuner's cost terms)
  std::vector<CostBreakdown> before_scenarios, after_scenarios;
  OptimizeResult opt;                        // the optimiser's own result and history
  Problem tuned;                             // the problem with the tuned gains
  TuneSpec tuned_spec;                       // the [tune] that reloads with it (K_scale bounds rescaled)
  std::vector<RequirementCheck> requirements;  // each requirement re-simulated at the tuned gains
  int interrupted = 0;  // the signal that stopped the search (keep_best_on_interrupt): u is the best so far

  bool feasible() const {
    for (const auto& r : requirements)
      if (!r.holds) return false;
    return true;
  }
};

/// "" when `optimizer` (nlopt:NAME, ceres, ceres:numeric) and `local` (an NLopt name, or "")
/// are optimisers run_tune takes, else the rule broken: checked before any work.
std::string optimizer_rule(const std::string& optimizer, const std::string& local = "");

/// Minimises the cost of `spec` from the problem's gains (and multistart − 1 seeded starts);
/// with [[tune.requirement]]s as constraints (NLopt's constrained algorithms), the result is
/// the best feasible point evaluated (else the least violating), re-simulated and checked.
/// Throws UsageError for a bad optimiser name or one that cannot take the
/// requirements.
TuneResult run_tune(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings);

/// One point of a trade-off: the two goals' raw values, the ε it was solved under (∞ for the
/// two ends), the gains, the problem that replays it, and its requirements re-simulated.
struct ParetoPoint {
  double a = 0, b = 0, epsilon = 0;
  std::vector<double> u;
  Problem problem;
  TuneSpec tuned_spec;  // the [tune] that reloads with it
  std::vector<RequirementCheck> requirements;
  bool feasible = false;
  long evaluations = 0;
};
struct ParetoResult {
  int goal_a = 0, goal_b = 0;       // CostTerm indices
  std::vector<ParetoPoint> points;  // feasible and mutually non-dominated, by increasing a
  int candidates = 0;               // points solved (ends included)
};
/// The trade-off between two cost terms (CostTerm indices; their raw, unweighted values, the
/// mean over the scenarios) under the requirements, by the ε-constraint method: minimise A
/// and B alone, then A subject to B ≤ ε for `points` − 2 values of ε evenly between them.
/// Needs a constrained NLopt algorithm (LN_COBYLA, GN_ISRES, AUGLAG).
ParetoResult pareto_front(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings, int goal_a, int goal_b,
                          int points);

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
