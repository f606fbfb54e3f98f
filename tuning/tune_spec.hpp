#pragma once
// What a problem file's [tune] section asks for: the parameters to tune (with bounds and
// scale), the weights of the cost terms, the scenarios of a robust tuning and how their
// costs aggregate. Read through the schema (tune_schema.cpp) from the same document as
// the problem.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "src/names.hpp"
#include "src/problem.hpp"
#include "src/schema.hpp"

namespace ftstune {

/// One tunable parameter (tuning/tunables.hpp names them), searched in [lower, upper] on a
/// linear or log scale.
struct TuneParameter {
  std::string name;
  double lower = 0, upper = 0;
  bool log_scale = false;
};

/// Weights of the cost terms over a closed-loop rollout (tuning/cost.hpp); 0 drops a term.
struct CostWeights {
  double position = 1.0;   // Σ |b̃_k|² Δt            (m² s)
  double attitude = 1.0;   // Σ Φ_att,k Δt (eq 96)    (rad s)
  double effort = 0.0;     // Σ ((f_k − mg)² + |τ_k|²) Δt
  double settling = 0.0;   // settling time to settle_tol (T when never settled)
  double terminal = 0.0;   // |b̃_N|² + Φ_att,N²
  double actuator = 0.0;   // Σ (excess of f over [thrust_min, thrust_max], of |τ| over torque_max)² Δt
  double lyapunov = 0.0;   // Σ of the significant positive increments of V (eq 97's V)
  double settle_tol = 1e-3;        // m
  double thrust_min = 0.0;         // N
  double thrust_max = -1.0;        // N; < 0 means 2 m g
  double torque_max = 10.0;        // N m
  double divergence_penalty = 1e6; // finite cost of a diverged or singular rollout
};

/// A scenario of robust tuning: the problem on its own (Δt, T), optionally from its own
/// initial state and with its own disturbance seed.
struct ScenarioOverride {
  double dt = 0.01, tf = 5.0;
  std::optional<Vec3d> b0, v0, Omega0;
  std::optional<Mat3d> R0;
  std::optional<std::uint64_t> seed;  // replaces both disturbances' seeds
  // the vehicle of this scenario (vehicle.m, vehicle.J, ...): a robust tuning over a range of
  // vehicles; absent values are the problem's [vehicle]
  std::optional<double> vehicle_m, vehicle_motor_tau;
  std::optional<Mat3d> vehicle_J;
  std::optional<double> vehicle_delay_steps;
};

/// A hard requirement on a measured figure of the tuned closed loop ([[tune.requirement]]):
/// `figure relation bound`, over every scenario (`each`), or their worst or mean.
enum class RequirementFigure {
  settling_time, final_position_error, final_attitude_error, max_thrust, min_thrust, max_torque,
  significant_increments, dV_max,
  failure_probability_upper  // over a small seeded campaign of the problem's [campaign] population
};
enum class Relation { at_most, at_least, equal };
enum class ScenarioAggregate { each, worst, mean };

template <>
struct EnumNames<RequirementFigure> {
  static constexpr std::pair<RequirementFigure, const char*> list[] = {
      {RequirementFigure::settling_time, "settling_time"},
      {RequirementFigure::final_position_error, "final_position_error"},
      {RequirementFigure::final_attitude_error, "final_attitude_error"},
      {RequirementFigure::max_thrust, "max_thrust"},
      {RequirementFigure::min_thrust, "min_thrust"},
      {RequirementFigure::max_torque, "max_torque"},
      {RequirementFigure::significant_increments, "significant_increments"},
      {RequirementFigure::dV_max, "dV_max"},
      {RequirementFigure::failure_probability_upper, "failure_probability_upper"}};
};
template <>
struct EnumNames<Relation> {
  static constexpr std::pair<Relation, const char*> list[] = {
      {Relation::at_most, "<="}, {Relation::at_least, ">="}, {Relation::equal, "=="}};
};
template <>
struct EnumNames<ScenarioAggregate> {
  static constexpr std::pair<ScenarioAggregate, const char*> list[] = {
      {ScenarioAggregate::each, "each"}, {ScenarioAggregate::worst, "worst"}, {ScenarioAggregate::mean, "mean"}};
};

/// The Lyapunov function a significant_increments or dV_max requirement reads.
enum class LyapunovFunction { V, V_pos, V_att, V_l };
template <>
struct EnumNames<LyapunovFunction> {
  static constexpr std::pair<LyapunovFunction, const char*> list[] = {
      {LyapunovFunction::V, "V"}, {LyapunovFunction::V_pos, "V_pos"}, {LyapunovFunction::V_att, "V_att"},
      {LyapunovFunction::V_l, "V_l"}};
};

struct Requirement {
  RequirementFigure figure = RequirementFigure::settling_time;
  Relation relation = Relation::at_most;
  double bound = 0;
  LyapunovFunction function = LyapunovFunction::V;  // significant_increments, dV_max
  ScenarioAggregate over = ScenarioAggregate::each;
  long samples = 100;  // failure_probability_upper: campaign samples per evaluation (seeded)
};

struct TuneSpec {
  Scheme scheme = Scheme::discrete;
  std::vector<TuneParameter> parameters;
  CostWeights weights;
  std::vector<ScenarioOverride> scenarios;  // empty: the problem's own scenario
  bool worst_case = false;                  // aggregate = "worst" (else "mean")
  std::vector<Requirement> requirements;    // hard constraints (solved as constraints, not penalties)
};

/// A problem file with a [tune] section.
struct TuningProblem {
  Problem problem;
  TuneSpec tune;
};

/// [tune] and its sub-tables, bound to `spec`; rules that need the problem read `pb`.
Section tune_section(TuneSpec& spec, const Problem& pb);
/// The document's [tune], or nullopt when it has none.
std::optional<TuneSpec> read_tune(const ProblemDocument& doc, const Problem& pb);
/// [tune] as TOML (section_toml of tune_section).
std::string tune_to_toml(const TuneSpec& spec, const Problem& pb);

/// Loads a problem file that must have a [tune] section (else a ProblemError).
TuningProblem load_tuning_problem(const std::string& path, const std::vector<std::string>& overrides = {});
TuningProblem parse_tuning_problem(const std::string& text, const std::string& name,
                                   const std::vector<std::string>& overrides = {});

}  // namespace ftstune
