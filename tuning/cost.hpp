#pragma once
// Cost of a set of gains over closed-loop rollouts: weighted terms per scenario
// (CostWeights), aggregated over the scenarios as mean or worst case. Scenario rollouts
// run on a thread pool; each scenario's cost is computed alone and the aggregation runs
// in a fixed order, so results do not depend on the number of threads.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "src/problem.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "tuning/tune_spec.hpp"

namespace ftstune {
namespace batch {
class RolloutEngine;
}

enum CostTerm { kPosition, kAttitude, kEffort, kSettling, kTerminal, kActuator, kLyapunov, kPenalty, kNumTerms };
inline const char* cost_term_name(int i) {
  static const char* names[] = {"position", "attitude", "effort", "settling", "terminal", "actuator", "lyapunov",
                                "divergence"};
  return names[i];
}

/// Each term's weighted value and the total. A diverged, singular or non-finite rollout
/// costs the divergence penalty (finite) and carries the rollout's status.
struct CostBreakdown {
  std::array<double, kNumTerms> terms{};
  double total = 0;
  StatusCode status = StatusCode::ok;
};

/// The scenarios of a tuning problem, each a complete Problem (Δt, T, initial state, seed applied).
std::vector<Problem> tuning_scenarios(const Problem& pb, const TuneSpec& spec);

/// Cost of one rollout of `model` already in `ws` (rows valid up to res.rows).
CostBreakdown rollout_cost(const ClosedLoopModel<double>& model, const CostWeights& w, const RolloutResult& res,
                           const RolloutWorkspace<double>& ws);

/// Evaluates the cost of optimiser variables u over every scenario (double rollouts, through
/// the rollout engine, batch/engine.hpp): scenarios of one family (time grid, reference,
/// options, sensing, delay) fly side by side in SIMD lanes (bitwise the scalar rollout, so the
/// costs are the same bits); `lanes` false: each through rollout().
class CostEvaluator {
 public:
  /// Throws UsageError for a $FTSTUNE_SIMD_ISA naming no kernel here (when lanes
  /// would be used).
  CostEvaluator(const Problem& pb, const TuneSpec& spec, int threads, bool lanes = true);
  ~CostEvaluator();
  /// Aggregated cost; per-scenario breakdowns in `per_scenario` and the runs' summaries in
  /// `summaries` (settling to the cost's settle_tol) if non-null.
  CostBreakdown evaluate(const std::vector<double>& u, std::vector<CostBreakdown>* per_scenario = nullptr,
                         std::vector<RunSummary>* summaries = nullptr);
  const std::vector<Problem>& scenarios() const { return scenarios_; }
  /// Groups of scenarios flown side by side in lanes (0: every scenario alone).
  int lane_groups() const;

 private:
  Problem pb_;
  TuneSpec spec_;
  std::vector<Problem> scenarios_;
  std::vector<Problem> flown_;              // the scenarios with the evaluated gains
  std::vector<const Problem*> runs_;        // &flown_[i]
  std::unique_ptr<batch::RolloutEngine> engine_;
  int lane_groups_ = 0;
};

}  // namespace ftstune
