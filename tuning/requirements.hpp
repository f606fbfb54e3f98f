#pragma once
// Hard requirements of a tuning ([[tune.requirement]]) as inequality constraints g ≤ 0 for
// NLopt, and the check of a result against them. Each requirement reads a figure of each
// scenario's RunSummary; `over` makes it one constraint per scenario (each), or one on the
// worst or mean value. Constraints are normalised by the bound (|bound|, or 1 at 0):
//   figure <= bound:  g = (figure − bound)/scale      figure >= bound:  g = (bound − figure)/scale
//   count == bound:   g = count − bound (a count is never below its bound of 0 ... n)
// A run that failed (diverged, singular, ...) violates every requirement (g = 1e3).
// failure_probability_upper is one constraint on the whole population (not per scenario).
// The settling time of a run that never settles is T in the reports; for the optimiser it is
// extended by the final error, T (1 + log10(|b̃_T| / settle_tol)), so that g still points
// towards settling rather than being flat.

#include <functional>
#include <string>
#include <vector>

#include "src/run_summary.hpp"
#include "tuning/tune_spec.hpp"

namespace ftstune {

/// The number of constraints of the requirements over `scenarios` scenarios.
int constraint_count(const TuneSpec& spec, size_t scenarios);

/// A population requirement's figure (failure_probability_upper) at the point being judged;
/// empty: not available (such a requirement then counts as violated).
using PopulationFigure = std::function<double(const Requirement&)>;

/// Fills g[0 .. constraint_count) from the scenarios' summaries (in scenario order).
void requirement_constraints(const TuneSpec& spec, const std::vector<RunSummary>& runs, double* g,
                             const PopulationFigure& population = {});

/// A requirement checked on a result: its value (NaN when the figure does not exist, e.g. a
/// failed run), whether it holds, and whether it binds (the value within 1 % of the bound, |bound| or 1 at 0:
/// the constraint is active at that point).
struct RequirementCheck {
  std::string name;   // e.g. "settling_time <= 1.5 (worst)" or "... (dt=0.01 T=5)"
  double value = 0, bound = 0;
  bool holds = false, binds = false;
};
std::vector<RequirementCheck> check_requirements(const TuneSpec& spec, const std::vector<Problem>& scenarios,
                                                 const std::vector<RunSummary>& runs,
                                                 const PopulationFigure& population = {});

/// The requirement's figure in one run (NaN where it does not exist).
double requirement_figure(const Requirement& r, const RunSummary& s);

}  // namespace ftstune
