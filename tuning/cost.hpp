#pragma once
// Cost of a set of gains over closed-loop rollouts: weighted terms per scenario
// (CostWeights), aggregated over the scenarios as mean or worst case. Scenario rollouts
// run on a thread pool; each scenario's cost is computed alone and the aggregation runs
// in a fixed order, so results do not depend on the number of threads.

#include <array>
#include <string>
#include <vector>

#include "increments.hpp"
#include "problem.hpp"
#include "rollout.hpp"
#include "thread_pool.hpp"

namespace ftstune {

enum CostTerm { kPosition, kAttitude, kEffort, kSettling, kTerminal, kActuator, kLyapunov, kPenalty, kNumTerms };
inline const char* cost_term_name(int i) {
  static const char* names[] = {"position", "attitude", "effort", "settling", "terminal", "actuator", "lyapunov",
                                "divergence"};
  return names[i];
}

/// Each term's weighted value and the total. `finite` is false only if something upstream
/// produced a non-finite value; it is then replaced by the divergence penalty.
struct CostBreakdown {
  std::array<double, kNumTerms> terms{};
  double total = 0;
  RolloutStatus status = RolloutStatus::ok;
};

/// The scenarios of a tuning problem, each a complete Problem (Δt, T, initial state, seed applied).
std::vector<Problem> tuning_scenarios(const Problem& pb);

/// Cost of one rollout already in `ws` (rows valid up to res.rows).
CostBreakdown rollout_cost(const Problem& pb, const CostWeights& w, const RolloutResult& res,
                           const RolloutWorkspace<double>& ws);

/// Evaluates the cost of optimiser variables u over every scenario (double rollouts).
class CostEvaluator {
 public:
  CostEvaluator(const Problem& pb, int threads);
  /// Aggregated cost; per-scenario breakdowns in `per_scenario` if non-null.
  CostBreakdown evaluate(const std::vector<double>& u, std::vector<CostBreakdown>* per_scenario = nullptr);
  const std::vector<Problem>& scenarios() const { return scenarios_; }
  const Problem& problem() const { return pb_; }
  long evaluations() const { return evaluations_; }

 private:
  Problem pb_;
  std::vector<Problem> scenarios_;
  std::vector<RolloutWorkspace<double>> workspaces_;
  ThreadPool pool_;
  long evaluations_ = 0;
};

}  // namespace ftstune
