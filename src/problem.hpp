#pragma once
// A problem: plant + scenario + gains of both schemes + options + disturbances + the
// CVODE settings. Validated once where it enters (problem_schema.cpp); the core assumes a
// valid problem. Sections read by higher layers ([tune], ...) are not part of it.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/attitude_law.hpp"
#include "src/desired_attitude.hpp"
#include "src/disturbance.hpp"
#include "src/errors.hpp"
#include "src/gains.hpp"
#include "src/names.hpp"
#include "src/reference.hpp"
#include "src/vehicle.hpp"

namespace ftstune {

enum class Scheme { discrete, continuous };
enum class DesiredAttitudeMode { predictive, lagged };
enum class Coupling { underactuated, fully_actuated };
enum class DesiredRates { predictive, backward };
enum class CvodeMethod { bdf, adams };
enum class CvodeMode { sampled, continuous };
enum class CvodeHold { thrust, force };

template <>
struct EnumNames<Scheme> {
  static constexpr std::pair<Scheme, const char*> list[] = {{Scheme::discrete, "discrete"},
                                                            {Scheme::continuous, "continuous"}};
};
template <>
struct EnumNames<DesiredAttitudeMode> {
  static constexpr std::pair<DesiredAttitudeMode, const char*> list[] = {
      {DesiredAttitudeMode::predictive, "predictive"}, {DesiredAttitudeMode::lagged, "lagged"}};
};
template <>
struct EnumNames<Coupling> {
  static constexpr std::pair<Coupling, const char*> list[] = {{Coupling::underactuated, "underactuated"},
                                                              {Coupling::fully_actuated, "fully_actuated"}};
};
template <>
struct EnumNames<DesiredRates> {
  static constexpr std::pair<DesiredRates, const char*> list[] = {{DesiredRates::predictive, "predictive"},
                                                                  {DesiredRates::backward, "backward"}};
};
template <>
struct EnumNames<CvodeMethod> {
  static constexpr std::pair<CvodeMethod, const char*> list[] = {{CvodeMethod::bdf, "bdf"},
                                                                 {CvodeMethod::adams, "adams"}};
};
template <>
struct EnumNames<CvodeHold> {
  static constexpr std::pair<CvodeHold, const char*> list[] = {{CvodeHold::thrust, "thrust"}, {CvodeHold::force, "force"}};
};
template <>
struct EnumNames<CvodeMode> {
  static constexpr std::pair<CvodeMode, const char*> list[] = {{CvodeMode::sampled, "sampled"},
                                                               {CvodeMode::continuous, "continuous"}};
};

/// A time grid: step Δt and horizon T (a whole number of steps).
struct TimeGrid {
  double dt = 0.01;
  double tf = 5.0;
  long steps() const { return std::lround(tf / dt); }
};

struct Scenario {
  Reference reference;
  double dt = 0.01;
  double tf = 5.0;
  Vec3d b0 = Vec3d(1, 0, 0);
  Vec3d v0 = Vec3d::Zero();
  Mat3d R0 = Mat3d::Identity();
  Vec3d Omega0 = Vec3d::Zero();
  std::vector<TimeGrid> study;  // the (Δt, T) pairs of the paper's study
  long max_steps = 1000000;     // refuse grids with more steps (a run holds ~0.8 kB per step)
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

  /// The same options to the bit (+0 is not −0), as Reference's ==.
  friend bool operator==(const Options& a, const Options& b) {
    return a.thrust == b.thrust && a.desired_attitude == b.desired_attitude && a.coupling == b.coupling &&
           a.continuous_torque == b.continuous_torque && a.desired_rates == b.desired_rates &&
           same_bits(a.heading, b.heading) && same_bits(a.max_position_error, b.max_position_error) &&
           same_bits(a.max_angular_velocity, b.max_angular_velocity);
  }
  friend bool operator!=(const Options& a, const Options& b) { return !(a == b); }
};

/// SUNDIALS CVODE settings of the continuous-time plant ([cvode] in a problem file).
struct CvodeSettings {
  double rtol = 1e-10;      // relative tolerance
  double atol = 1e-10;      // absolute tolerance, every component (m, m/s, quaternion, rad/s)
  CvodeMethod method = CvodeMethod::bdf;
  long max_steps = 100000;  // per sample interval (sampled) or per output interval
  CvodeMode mode = CvodeMode::sampled;
  double v_stop = 1e-8;     // continuous mode: stop once the translational or the attitude V is below
                            // v_stop (the law is not Lipschitz at zero error); 0 = never stop
  CvodeHold hold = CvodeHold::thrust;  // sampled mode, underactuated: hold f_k and τ_k (the force turns
                                       // with the body, R(t) e3), or hold the inertial vector f_k R_k e3
};

struct Disturbances {
  Disturbance force;   // φ_D, inertial frame (N)
  Disturbance torque;  // τ_D, body frame (N m)
};

struct Problem {
  std::string source = "<built-in>";  // file it came from
  Plant plant;                        // the model the laws and their predictions use
  Scenario scenario;
  DiscreteGains discrete;
  ContinuousGains continuous;
  Options options;
  Disturbances disturbance;
  CvodeSettings cvode;
  VehicleSpec vehicle;   // the vehicle that flies, where it differs from the model
  SensorNoise sensor;    // what the laws read

  /// The simulated vehicle's rigid body: the model's unless [vehicle] says otherwise.
  Plant vehicle_plant() const { return {vehicle.m.value_or(plant.m), plant.g, vehicle.J.value_or(plant.J)}; }

  TimeGrid grid() const { return {scenario.dt, scenario.tf}; }
  long steps() const { return grid().steps(); }
  /// The problem on another time grid (Δt, T).
  Problem on_grid(const TimeGrid& g) const {
    Problem p = *this;
    p.scenario.dt = g.dt;
    p.scenario.tf = g.tf;
    return p;
  }
};

}  // namespace ftstune
