#pragma once
// trajectory = "csv": a file of rows t, x, y, z [, yaw] read into a Reference's waypoints,
// times and yaws (the min-snap spline through them is then Reference::build_path's).

#include <cstddef>
#include <string>

#include "src/reference.hpp"

namespace ftstune {

inline constexpr std::size_t kMaxTrajectoryCsvBytes = std::size_t(16) << 20;
inline constexpr long kMaxTrajectoryCsvRows = 100000;

/// Reads `path` (shown as `shown` in messages) into r.waypoints, r.times and r.yaws.
/// The header is `t,x,y,z` or `t,x,y,z,yaw` (spaces around names allowed); each row holds that
/// many finite numbers; t starts at 0 and increases strictly; at least 2 rows, at most
/// kMaxTrajectoryCsvRows, a file of at most kMaxTrajectoryCsvBytes. Returns "" or
/// "<shown>:<line>: <rule>" (the line 0 for the file as a whole).
std::string read_trajectory_csv(const std::string& path, const std::string& shown, Reference& r);

}  // namespace ftstune
