#pragma once
// Desired position trajectories b_d(t) with analytic derivatives up to the fourth
// (the continuous laws need v̇_d; a continuous-time desired attitude needs jerk and snap).

#include <cmath>
#include <string>

#include "src/bits.hpp"
#include "src/names.hpp"
#include "src/so3.hpp"

namespace ftstune {

enum class TrajectoryKind { helix, hover, line };
template <>
struct EnumNames<TrajectoryKind> {
  static constexpr std::pair<TrajectoryKind, const char*> list[] = {
      {TrajectoryKind::helix, "helix"}, {TrajectoryKind::hover, "hover"}, {TrajectoryKind::line, "line"}};
};

/// b_d and its time derivatives at one instant.
struct ReferenceSample {
  Vec3d b, v, a, j, s;  // position, velocity, acceleration, jerk, snap
};

/// helix: b_d = center + [r_x sin ωt, r_y cos ωt, climb·t]  (section 8: r = (0.4, 0.6), ω = π, climb 0.4)
/// hover: b_d = point
/// line:  b_d = start + velocity·t
struct Reference {
  TrajectoryKind kind = TrajectoryKind::helix;
  Vec3d center = Vec3d::Zero();
  double radius_x = 0.4, radius_y = 0.6, omega = M_PI, climb = 0.4;
  Vec3d point = Vec3d::Zero();
  Vec3d start = Vec3d::Zero();
  Vec3d velocity = Vec3d::Zero();

  /// The same parameters to the bit (+0 is not −0): the same samples, so a workspace or a
  /// lane family may share them.
  bool operator==(const Reference& o) const {
    return kind == o.kind && same_bits(center, o.center) && same_bits(radius_x, o.radius_x) &&
           same_bits(radius_y, o.radius_y) && same_bits(omega, o.omega) && same_bits(climb, o.climb) &&
           same_bits(point, o.point) && same_bits(start, o.start) && same_bits(velocity, o.velocity);
  }
  bool operator!=(const Reference& o) const { return !(*this == o); }

  ReferenceSample at(double t) const {
    ReferenceSample r;
    r.b = r.v = r.a = r.j = r.s = Vec3d::Zero();
    switch (kind) {
      case TrajectoryKind::helix: {
        const double w = omega, sn = std::sin(w * t), cs = std::cos(w * t);
        r.b = center + Vec3d(radius_x * sn, radius_y * cs, climb * t);
        r.v = Vec3d(radius_x * w * cs, -radius_y * w * sn, climb);
        r.a = Vec3d(-radius_x * w * w * sn, -radius_y * w * w * cs, 0.0);
        r.j = Vec3d(-radius_x * w * w * w * cs, radius_y * w * w * w * sn, 0.0);
        r.s = Vec3d(radius_x * w * w * w * w * sn, radius_y * w * w * w * w * cs, 0.0);
        break;
      }
      case TrajectoryKind::hover:
        r.b = point;
        break;
      case TrajectoryKind::line:
        r.b = start + velocity * t;
        r.v = velocity;
        break;
    }
    return r;
  }
};

}  // namespace ftstune
