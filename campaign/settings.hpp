#pragma once
// [campaign]: what a Monte Carlo verification campaign samples, how it flies each sample
// and what a sample must do to pass. Read once, where it enters (campaign_section, from
// the schema); everything downstream assumes valid settings.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "src/problem.hpp"
#include "src/schema.hpp"

namespace ftstune::campaign {

/// How the initial attitude is perturbed: R0 = R0_scenario exp(r^) with r
///   none:  r = 0
///   ball:  uniform in the Euclidean ball |r| <= max_angle (angle density 3θ²/θm³)
///   haar:  the Haar measure of SO(3) restricted to angles <= max_angle
///   so3:   uniform over all of SO(3) (Haar; max_angle not used)
enum class AttitudeKind { none, ball, haar, so3 };
/// A perturbation of a vector: none, uniform in the box [−half_width, half_width),
/// uniform in the ball of `radius`, or Gaussian with per-axis `std`.
enum class VectorKind { none, box, ball, gaussian };
/// Position and velocity perturbations are added to the scenario's b0, v0 or to the
/// reference's b_d(0), v_d(0).
enum class Origin { scenario, reference };
/// One factor for all of J (J' = s J) or one per body axis (J' = D J D, D = diag(√s_i)).
enum class InertiaMode { common, per_axis };
enum class CampaignPlant { lgvi, cvode };
/// Which V must show no significant increase: V of (97) (total), the scheme's own, or none.
enum class LyapunovCriterion { off, total, own };
/// The figure the worst samples are ranked by (failing samples first).
enum class WorstBy { final_position_error, final_attitude_error, settling_time, dV_max };

struct AttitudeDistribution {
  AttitudeKind kind = AttitudeKind::none;
  double max_angle = M_PI / 3;  // rad
};

struct VectorDistribution {
  VectorKind kind = VectorKind::none;
  Vec3d half_width = Vec3d::Zero();  // box
  double radius = 0;                 // ball
  Vec3d sigma = Vec3d::Zero();       // gaussian: standard deviations
  Origin origin = Origin::scenario;  // position and velocity only
};

struct VehicleDistribution {
  std::array<double, 2> mass{1, 1};     // factors of the vehicle's mass ([vehicle].m, else plant.m)
  std::array<double, 2> inertia{1, 1};  // factors of its inertia
  InertiaMode inertia_mode = InertiaMode::common;
  bool samples_mass() const { return mass[0] != 1 || mass[1] != 1; }
  bool samples_inertia() const { return inertia[0] != 1 || inertia[1] != 1; }
};

/// A sampled disturbance of one kind: constant (magnitude × a uniform direction),
/// sinusoidal (that vector × sin(ω t + φ), ω uniform in `omega`, φ uniform in [0, 2π)) or
/// random (|d| <= magnitude, its seed drawn from the sample's); none keeps the problem's.
struct DisturbanceDistribution {
  DisturbanceKind kind = DisturbanceKind::none;
  std::array<double, 2> magnitude{0, 0};  // N or N m, uniform in [lo, hi]
  std::array<double, 2> omega{1, 1};      // rad/s (sinusoidal)
};

/// The pass criteria. A sample passes when it meets every one that is on.
struct Criteria {
  double track_tolerance = 1e-3;            // m: |b − b_d| must stay below it ...
  std::optional<double> track_by;           // s: ... from this time on (default: the shortest horizon)
  double attitude_tolerance = 1e-2;         // rad: the final attitude error (96) (0: not checked)
  std::optional<double> thrust_max, thrust_min, torque_max;  // N, N, N m: the commanded inputs
  LyapunovCriterion lyapunov = LyapunovCriterion::total;
};

struct CampaignSettings {
  long samples = 1000;
  std::uint64_t seed = 1;
  Scheme scheme = Scheme::discrete;
  CampaignPlant plant = CampaignPlant::lgvi;
  std::vector<TimeGrid> grids;  // each sample flies one, uniformly drawn (default: the scenario's)
  long block_size = 1024;
  double confidence = 0.95;
  long worst = 10;
  WorstBy worst_by = WorstBy::final_position_error;
  std::optional<double> max_failure_probability;  // the claim checked against the upper bound
  AttitudeDistribution attitude;
  VectorDistribution angular_velocity, position, velocity;
  VehicleDistribution vehicle;
  DisturbanceDistribution force, torque;
  Criteria criteria;
};

/// The [campaign] section bound to `c`; `pb` is the problem it samples around (its grids
/// bound campaign.grids and criteria.track_by).
Section campaign_section(CampaignSettings& c, const Problem& pb);
/// [campaign] of a document, or nullopt when it has none.
std::optional<CampaignSettings> read_campaign(const ProblemDocument& doc, const Problem& pb);

}  // namespace ftstune::campaign

namespace ftstune {
template <>
struct EnumNames<campaign::AttitudeKind> {
  static constexpr std::pair<campaign::AttitudeKind, const char*> list[] = {{campaign::AttitudeKind::none, "none"},
                                                                            {campaign::AttitudeKind::ball, "ball"},
                                                                            {campaign::AttitudeKind::haar, "haar"},
                                                                            {campaign::AttitudeKind::so3, "so3"}};
};
template <>
struct EnumNames<campaign::VectorKind> {
  static constexpr std::pair<campaign::VectorKind, const char*> list[] = {{campaign::VectorKind::none, "none"},
                                                                          {campaign::VectorKind::box, "box"},
                                                                          {campaign::VectorKind::ball, "ball"},
                                                                          {campaign::VectorKind::gaussian, "gaussian"}};
};
template <>
struct EnumNames<campaign::Origin> {
  static constexpr std::pair<campaign::Origin, const char*> list[] = {{campaign::Origin::scenario, "scenario"},
                                                                      {campaign::Origin::reference, "reference"}};
};
template <>
struct EnumNames<campaign::InertiaMode> {
  static constexpr std::pair<campaign::InertiaMode, const char*> list[] = {{campaign::InertiaMode::common, "common"},
                                                                           {campaign::InertiaMode::per_axis, "per_axis"}};
};
template <>
struct EnumNames<campaign::CampaignPlant> {
  static constexpr std::pair<campaign::CampaignPlant, const char*> list[] = {{campaign::CampaignPlant::lgvi, "lgvi"},
                                                                             {campaign::CampaignPlant::cvode, "cvode"}};
};
template <>
struct EnumNames<campaign::LyapunovCriterion> {
  static constexpr std::pair<campaign::LyapunovCriterion, const char*> list[] = {
      {campaign::LyapunovCriterion::off, "off"},
      {campaign::LyapunovCriterion::total, "total"},
      {campaign::LyapunovCriterion::own, "own"}};
};
template <>
struct EnumNames<campaign::WorstBy> {
  static constexpr std::pair<campaign::WorstBy, const char*> list[] = {
      {campaign::WorstBy::final_position_error, "final_position_error"},
      {campaign::WorstBy::final_attitude_error, "final_attitude_error"},
      {campaign::WorstBy::settling_time, "settling_time"},
      {campaign::WorstBy::dV_max, "dV_max"}};
};
}  // namespace ftstune
