#pragma once
// Desired position trajectories b_d(t) with analytic derivatives up to the fourth
// (the continuous laws need v̇_d; a continuous-time desired attitude needs jerk and snap).

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/bits.hpp"
#include "src/min_snap.hpp"
#include "src/names.hpp"
#include "src/so3.hpp"

namespace ftstune {

enum class TrajectoryKind { helix, hover, line, circle, lemniscate, waypoints, csv };
template <>
struct EnumNames<TrajectoryKind> {
  static constexpr std::pair<TrajectoryKind, const char*> list[] = {
      {TrajectoryKind::helix, "helix"},           {TrajectoryKind::hover, "hover"},
      {TrajectoryKind::line, "line"},             {TrajectoryKind::circle, "circle"},
      {TrajectoryKind::lemniscate, "lemniscate"}, {TrajectoryKind::waypoints, "waypoints"},
      {TrajectoryKind::csv, "csv"}};
};

template <>
struct EnumNames<MinSnapSpline::Ends> {
  static constexpr std::pair<MinSnapSpline::Ends, const char*> list[] = {{MinSnapSpline::Ends::rest, "rest"},
                                                                        {MinSnapSpline::Ends::natural, "natural"}};
};

/// b_d and its time derivatives at one instant, and the heading ψ_d with its rates when the
/// trajectory gives one (has_yaw; else the desired attitude uses options.heading).
struct ReferenceSample {
  Vec3d b, v, a, j, s;  // position, velocity, acceleration, jerk, snap
  double yaw = 0, yaw_rate = 0, yaw_acc = 0;
  bool has_yaw = false;
  bool has_heading = false;  // b1c given as a vector (a caller's reference window, embed/)
  Vec3d heading = Vec3d::UnitX();
};

/// b1c of the desired attitude at a sample: the sample's own vector when it has one, else
/// [cos ψ_d, sin ψ_d, 0] when the trajectory has a heading, else `fixed` (options.heading).
inline Vec3d heading_at(const ReferenceSample& r, const Vec3d& fixed) {
  if (r.has_heading) return r.heading;
  return r.has_yaw ? Vec3d(std::cos(r.yaw), std::sin(r.yaw), 0.0) : fixed;
}

/// helix:      b_d = center + [r_x sin ωt, r_y cos ωt, climb·t]  (section 8: r = (0.4, 0.6), ω = π, climb 0.4)
/// hover:      b_d = point
/// line:       b_d = start + velocity·t
/// circle:     b_d = center + r (cos ωt u + sin ωt w), u, w an orthonormal basis of the plane normal
///             to n (u = e1's part normal to n, or e2's when n ∥ e1; w = n × u): anticlockwise about n
/// lemniscate: b_d = center + [a sin ωt, (a/2) sin 2ωt, climb·t]  (a figure-eight)
/// waypoints:  the minimum-snap spline through waypoints at times (src/min_snap.hpp)
/// csv:        the same spline through a file's rows t, x, y, z [, yaw]
/// Heading: yaw + yaw_rate·t when either is given, or the csv's yaw column (the same spline).
struct Reference {
  TrajectoryKind kind = TrajectoryKind::helix;
  Vec3d center = Vec3d::Zero();
  double radius_x = 0.4, radius_y = 0.6, omega = M_PI, climb = 0.4;
  Vec3d point = Vec3d::Zero();
  Vec3d start = Vec3d::Zero();
  Vec3d velocity = Vec3d::Zero();
  double circle_radius = 1.0;
  Vec3d normal = Vec3d::UnitZ();
  double lemniscate_a = 1.0, lemniscate_climb = 0.0;
  std::vector<Vec3d> waypoints;  // waypoints (csv: the file's rows)
  std::vector<double> times;     // their times, t_0 = 0 (from max_speed when it is set)
  std::optional<double> max_speed;
  MinSnapSpline::Ends ends = MinSnapSpline::Ends::rest;  // waypoints, csv: the spline's end conditions
  std::string file;              // csv: as written in the problem file
  std::string file_path;         // csv: the file read (relative to the problem file's folder)
  std::vector<double> yaws;      // csv (or a Python reference): the yaw at each time, unwrapped (empty: none)
  bool hold = false;             // csv: past the last row hold it (else a horizon beyond it is refused)
  std::optional<double> yaw, yaw_rate;
  std::shared_ptr<const MinSnapSpline> path, yaw_path;  // waypoints, csv: from build_path()

  bool spline() const { return kind == TrajectoryKind::waypoints || kind == TrajectoryKind::csv; }
  bool has_yaw() const { return yaw || yaw_rate || (spline() && !yaws.empty()); }

  /// Solves the min-snap spline through waypoints at times (and yaws); "" or what is wrong.
  std::string build_path() {
    path.reset();
    yaw_path.reset();
    if (waypoints.size() != times.size())
      return std::to_string(waypoints.size()) + " waypoints but " + std::to_string(times.size()) + " times";
    try {
      std::vector<std::vector<double>> v;
      for (const Vec3d& p : waypoints) v.push_back({p(0), p(1), p(2)});
      path = std::make_shared<const MinSnapSpline>(times, v, 3, ends);
      if (!yaws.empty()) {
        std::vector<std::vector<double>> y;
        for (double x : yaws) y.push_back({x});
        yaw_path = std::make_shared<const MinSnapSpline>(times, y, 1, ends);
      }
    } catch (const std::invalid_argument& e) {
      path.reset();
      return e.what();
    }
    return "";
  }

  /// The same parameters to the bit (+0 is not −0): the same samples, so a workspace or a
  /// lane family may share them.
  bool operator==(const Reference& o) const {
    auto same_opt = [](const std::optional<double>& x, const std::optional<double>& y) {
      return x.has_value() == y.has_value() && (!x || same_bits(*x, *y));
    };
    auto same_spline = [](const std::shared_ptr<const MinSnapSpline>& x, const std::shared_ptr<const MinSnapSpline>& y) {
      return x == y || (x && y && *x == *y);
    };
    return kind == o.kind && same_bits(center, o.center) && same_bits(radius_x, o.radius_x) &&
           same_bits(radius_y, o.radius_y) && same_bits(omega, o.omega) && same_bits(climb, o.climb) &&
           same_bits(point, o.point) && same_bits(start, o.start) && same_bits(velocity, o.velocity) &&
           same_bits(circle_radius, o.circle_radius) && same_bits(normal, o.normal) &&
           same_bits(lemniscate_a, o.lemniscate_a) && same_bits(lemniscate_climb, o.lemniscate_climb) &&
           same_opt(yaw, o.yaw) && same_opt(yaw_rate, o.yaw_rate) && same_spline(path, o.path) &&
           same_spline(yaw_path, o.yaw_path);
  }
  bool operator!=(const Reference& o) const { return !(*this == o); }

  /// The circle's plane basis (u, w): see above.
  std::pair<Vec3d, Vec3d> circle_basis() const {
    const Vec3d n = normal.normalized();
    Vec3d u = Vec3d::UnitX() - n.x() * n;
    if (u.norm() < 1e-6) u = Vec3d::UnitY() - n.y() * n;
    u.normalize();
    return {u, n.cross(u)};
  }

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
      case TrajectoryKind::circle: {
        const auto [u, w] = circle_basis();
        const double q = omega, cs = std::cos(q * t), sn = std::sin(q * t), R = circle_radius;
        const Vec3d radial = cs * u + sn * w, tangent = -sn * u + cs * w;
        r.b = center + R * radial;
        r.v = R * q * tangent;
        r.a = -R * q * q * radial;
        r.j = -R * q * q * q * tangent;
        r.s = R * q * q * q * q * radial;
        break;
      }
      case TrajectoryKind::lemniscate: {
        const double a = lemniscate_a, w = omega, s1 = std::sin(w * t), c1 = std::cos(w * t),
                     s2 = std::sin(2 * w * t), c2 = std::cos(2 * w * t);
        r.b = center + Vec3d(a * s1, a / 2 * s2, lemniscate_climb * t);
        r.v = Vec3d(a * w * c1, a * w * c2, lemniscate_climb);
        r.a = Vec3d(-a * w * w * s1, -2 * a * w * w * s2, 0.0);
        r.j = Vec3d(-a * w * w * w * c1, -4 * a * w * w * w * c2, 0.0);
        r.s = Vec3d(a * w * w * w * w * s1, 8 * a * w * w * w * w * s2, 0.0);
        break;
      }
      case TrajectoryKind::waypoints:
      case TrajectoryKind::csv: {
        if (!path) throw std::logic_error("a waypoints or csv reference is used before build_path()");
        for (int d = 0; d < 3; ++d) {
          const auto e = path->eval(t, d);
          r.b(d) = e[0], r.v(d) = e[1], r.a(d) = e[2], r.j(d) = e[3], r.s(d) = e[4];
        }
        if (yaw_path) {
          const auto e = yaw_path->eval(t, 0);
          r.yaw = e[0], r.yaw_rate = e[1], r.yaw_acc = e[2];
          r.has_yaw = true;
        }
        break;
      }
    }
    if (yaw || yaw_rate) {
      r.yaw = yaw.value_or(0.0) + yaw_rate.value_or(0.0) * t;
      r.yaw_rate = yaw_rate.value_or(0.0);
      r.yaw_acc = 0.0;
      r.has_yaw = true;
    }
    return r;
  }
};

}  // namespace ftstune
