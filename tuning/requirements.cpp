#include "tuning/requirements.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ftstune {
namespace {

constexpr double kFailed = 1e3;       // g of a requirement on a failed run
constexpr double kBindsWithin = 0.01;  // a requirement binds within 1 % of its bound (|bound|, or 1 at 0)

const IncrementStats& increments_of(const RunSummary& s, LyapunovFunction f) {
  switch (f) {
    case LyapunovFunction::V_pos: return s.pos;
    case LyapunovFunction::V_att: return s.att;
    case LyapunovFunction::V_l: return s.l;
    case LyapunovFunction::V: break;
  }
  return s.total;
}

bool population(const Requirement& r) { return r.figure == RequirementFigure::failure_probability_upper; }
bool per_scenario(const Requirement& r) { return r.over == ScenarioAggregate::each && !population(r); }

double scale_of(const Requirement& r) { return r.bound != 0 ? std::fabs(r.bound) : 1.0; }

/// The figure as the optimiser sees it: the settling time extended past T by the final error.
double optimizer_figure(const Requirement& r, const RunSummary& s) {
  if (r.figure == RequirementFigure::settling_time && !s.settling_time)
    return s.tf * (1 + std::max(0.0, std::log10(std::max(s.final_position_error, s.settle_tol) / s.settle_tol)));
  return requirement_figure(r, s);
}

double constraint_of(const Requirement& r, double value) {
  if (!std::isfinite(value)) return kFailed;
  switch (r.relation) {
    case Relation::at_most: return (value - r.bound) / scale_of(r);
    case Relation::at_least: return (r.bound - value) / scale_of(r);
    case Relation::equal: return value - r.bound;
  }
  return kFailed;
}

/// The value of a requirement over the scenarios by `over` (worst: the one furthest on the
/// wrong side of the bound); `figure` reads one run.
template <class Figure>
double aggregate(const Requirement& r, const std::vector<RunSummary>& runs, Figure figure) {
  double worst = 0, sum = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    const double v = runs[i].result.ok() ? figure(r, runs[i]) : NAN;
    if (!std::isfinite(v)) return NAN;
    const bool worse = r.relation == Relation::at_least ? v < worst : v > worst;
    if (i == 0 || worse) worst = v;
    sum += v;
  }
  return r.over == ScenarioAggregate::worst ? worst : sum / static_cast<double>(runs.size());
}

std::string describe(const Requirement& r) {
  std::ostringstream os;
  os << to_string(r.figure);
  if (r.figure == RequirementFigure::significant_increments || r.figure == RequirementFigure::dV_max)
    os << "(" << to_string(r.function) << ")";
  os << " " << to_string(r.relation) << " " << r.bound;
  return os.str();
}

}  // namespace

double requirement_figure(const Requirement& r, const RunSummary& s) {
  switch (r.figure) {
    case RequirementFigure::settling_time: return s.settling_time ? *s.settling_time : NAN;
    case RequirementFigure::final_position_error: return s.final_position_error;
    case RequirementFigure::final_attitude_error: return s.final_attitude_error;
    case RequirementFigure::max_thrust: return s.max_thrust;
    case RequirementFigure::min_thrust: return s.min_thrust;
    case RequirementFigure::max_torque: return s.max_torque;
    case RequirementFigure::significant_increments: return static_cast<double>(increments_of(s, r.function).significant);
    case RequirementFigure::dV_max: return increments_of(s, r.function).dV_max;
    case RequirementFigure::failure_probability_upper: break;  // a population's, not a run's
  }
  return NAN;
}

int constraint_count(const TuneSpec& spec, size_t scenarios) {
  int m = 0;
  for (const Requirement& r : spec.requirements) m += per_scenario(r) ? static_cast<int>(scenarios) : 1;
  return m;
}

void requirement_constraints(const TuneSpec& spec, const std::vector<RunSummary>& runs, double* g,
                             const PopulationFigure& figure) {
  int at = 0;
  for (const Requirement& r : spec.requirements) {
    if (population(r)) {
      g[at++] = constraint_of(r, figure ? figure(r) : NAN);
    } else if (r.over == ScenarioAggregate::each) {
      for (const RunSummary& s : runs) g[at++] = s.result.ok() ? constraint_of(r, optimizer_figure(r, s)) : kFailed;
    } else {
      g[at++] = constraint_of(r, aggregate(r, runs, optimizer_figure));
    }
  }
}

std::vector<RequirementCheck> check_requirements(const TuneSpec& spec, const std::vector<Problem>& scenarios,
                                                 const std::vector<RunSummary>& runs, const PopulationFigure& figure) {
  std::vector<RequirementCheck> out;
  auto add = [&](const Requirement& r, const std::string& where, double value) {
    RequirementCheck c;
    c.name = describe(r) + " (" + where + ")";
    c.value = value;
    c.bound = r.bound;
    c.holds = std::isfinite(value) && constraint_of(r, value) <= 0;
    c.binds = c.holds && r.relation != Relation::equal && std::fabs(value - r.bound) <= kBindsWithin * scale_of(r);
    out.push_back(c);
  };
  for (const Requirement& r : spec.requirements) {
    if (population(r)) {
      add(r, "[campaign], " + std::to_string(r.samples) + " samples", figure ? figure(r) : NAN);
    } else if (r.over == ScenarioAggregate::each) {
      for (size_t i = 0; i < runs.size(); ++i) {
        std::ostringstream where;
        where << "dt=" << scenarios[i].scenario.dt << " T=" << scenarios[i].scenario.tf;
        add(r, where.str(), runs[i].result.ok() ? requirement_figure(r, runs[i]) : NAN);
      }
    } else {
      add(r, to_string(r.over), aggregate(r, runs, requirement_figure));
    }
  }
  return out;
}

}  // namespace ftstune
