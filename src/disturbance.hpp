#pragma once
// Additive disturbances of the plant (15): a force φ_D (N, inertial frame) entering as
// φ̄D_k = Δt φ_D(t_k), and a torque τ_D (N m, body frame) entering as uD_k = Δt τ_D(t_k).

#include <cmath>
#include <cstdint>

#include "src/names.hpp"
#include "src/random.hpp"
#include "src/so3.hpp"

namespace ftstune {

enum class DisturbanceKind { none, constant, sinusoidal, random };
template <>
struct EnumNames<DisturbanceKind> {
  static constexpr std::pair<DisturbanceKind, const char*> list[] = {{DisturbanceKind::none, "none"},
                                                                     {DisturbanceKind::constant, "constant"},
                                                                     {DisturbanceKind::sinusoidal, "sinusoidal"},
                                                                     {DisturbanceKind::random, "random"}};
};

/// constant:   d(t) = vector
/// sinusoidal: d(t) = vector · sin(omega t + phase)
/// random:     d_k uniform in the ball |d| ≤ bound, drawn from (seed, k) alone
///             (counter-based SplitMix64: the same seed gives the same sequence on
///             every platform, whatever else was drawn before)
struct Disturbance {
  DisturbanceKind kind = DisturbanceKind::none;
  Vec3d vector = Vec3d::Zero();
  double omega = 0.0;   // rad/s
  double phase = 0.0;   // rad
  double bound = 0.0;   // for random
  std::uint64_t seed = 0;

  Vec3d at(double t, long step) const {
    switch (kind) {
      case DisturbanceKind::none: return Vec3d::Zero();
      case DisturbanceKind::constant: return vector;
      case DisturbanceKind::sinusoidal: return vector * std::sin(omega * t + phase);
      case DisturbanceKind::random: return bound * unit_ball(step);
    }
    return Vec3d::Zero();
  }

  static std::uint64_t splitmix64(std::uint64_t x) { return ftstune::splitmix64(x); }

 private:
  /// A point uniform in the unit ball (uniform_in_unit_ball), the draws a function of (seed, step).
  Vec3d unit_ball(long step) const {
    CounterRng rng = CounterRng::from_state(splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(step))));
    return uniform_in_unit_ball(rng);
  }
};

}  // namespace ftstune
