#pragma once
// A problem: plant + scenario + gains of both schemes + options + disturbances.
// Validated once where it enters (problem_io.cpp); the core assumes a valid problem.

#include <stdexcept>
#include <string>
#include <vector>

#include "attitude_law.hpp"
#include "desired_attitude.hpp"
#include "disturbance.hpp"
#include "gains.hpp"
#include "reference.hpp"

namespace ftstune {

enum class Scheme { discrete, continuous };
inline const char* to_string(Scheme s);
enum class DesiredAttitudeMode { predictive, lagged };
enum class Coupling { underactuated, fully_actuated };
enum class DesiredRates { predictive, backward };

struct StudyCase {
  double dt;
  double tf;
};

struct Scenario {
  Reference reference;
  double dt = 0.01;
  double tf = 5.0;
  Vec3d b0 = Vec3d(1, 0, 0);
  Vec3d v0 = Vec3d::Zero();
  Mat3d R0 = Mat3d::Identity();
  Vec3d Omega0 = Vec3d::Zero();
  std::vector<StudyCase> study;
};

struct Options {
  ThrustMode thrust = ThrustMode::norm;
  DesiredAttitudeMode desired_attitude = DesiredAttitudeMode::predictive;
  Coupling coupling = Coupling::underactuated;
  ContinuousTorque continuous_torque = ContinuousTorque::derived;
  DesiredRates desired_rates = DesiredRates::predictive;
  Vec3d heading = Vec3d(1, 0, 0);        // b1c
  double max_position_error = 1e4;       // m: a rollout beyond this has diverged
  double max_angular_velocity = 1e4;     // rad/s: likewise
};

enum class CvodeMethod { bdf, adams };
enum class CvodeMode { sampled, continuous };

/// SUNDIALS CVODE settings of the continuous-time plant ([cvode] in a problem file).
struct CvodeSettings {
  double rtol = 1e-10;      // relative tolerance
  double atol = 1e-10;      // absolute tolerance, every component (m, m/s, quaternion, rad/s)
  CvodeMethod method = CvodeMethod::bdf;
  long max_steps = 100000;  // per sample interval (sampled) or per output interval
  CvodeMode mode = CvodeMode::sampled;
  double v_stop = 1e-8;     // continuous mode: stop once the translational or the attitude V is below
                            // v_stop (the law is not Lipschitz at zero error); 0 = never stop
};

struct Disturbances {
  Disturbance force;   // φ_D, inertial frame (N)
  Disturbance torque;  // τ_D, body frame (N m)
};

/// One tunable parameter: `name` is "discrete.<gain>" or "continuous.<gain>" (see
/// tuning/params.hpp for the list), searched in [lower, upper] on a linear or log scale.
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

/// A scenario of robust tuning: (Δt, T) and optionally its own initial state and seed.
struct TuneScenario {
  double dt = 0.01, tf = 5.0;
  bool has_b0 = false, has_v0 = false, has_Omega0 = false, has_seed = false;
  Vec3d b0 = Vec3d::Zero(), v0 = Vec3d::Zero(), Omega0 = Vec3d::Zero();
  std::uint64_t seed = 0;  // replaces both disturbances' seeds
};

struct TuneSpec {
  bool present = false;          // the file has a [tune] section
  Scheme scheme = Scheme::discrete;
  std::vector<TuneParameter> parameters;
  CostWeights weights;
  std::vector<TuneScenario> scenarios;  // empty: the problem's own scenario
  bool worst_case = false;              // aggregate = "worst" (else "mean")
};

struct Problem {
  std::string source = "<built-in>";  // file it came from
  Plant plant;
  Scenario scenario;
  DiscreteGains discrete;
  ContinuousGains continuous;
  Options options;
  Disturbances disturbance;
  CvodeSettings cvode;
  TuneSpec tune;

  long steps() const { return std::lround(scenario.tf / scenario.dt); }
};

/// Bad user input: names the file, the key and the rule it broke.
class ProblemError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline const char* to_string(Scheme s) { return s == Scheme::discrete ? "discrete" : "continuous"; }
inline const char* to_string(Coupling c) {
  return c == Coupling::underactuated ? "underactuated" : "fully_actuated";
}
inline const char* to_string(ThrustMode t) { return t == ThrustMode::norm ? "norm" : "projection"; }
inline const char* to_string(DesiredAttitudeMode d) {
  return d == DesiredAttitudeMode::predictive ? "predictive" : "lagged";
}
inline const char* to_string(ContinuousTorque c) {
  return c == ContinuousTorque::derived ? "derived" : "literal";
}
inline const char* to_string(CvodeMethod m) { return m == CvodeMethod::bdf ? "bdf" : "adams"; }
inline const char* to_string(CvodeMode m) { return m == CvodeMode::sampled ? "sampled" : "continuous"; }
inline const char* to_string(DesiredRates d) {
  return d == DesiredRates::predictive ? "predictive" : "backward";
}

}  // namespace ftstune
