#pragma once
// How far from the model can the vehicle be? For each way the vehicle may differ from the
// model — heavier or lighter, more or less inertia, a computation delay, an actuator lag —
// the largest deviation for which the closed loop still tracks, found by bisection (by a
// scan for the integer delay) on the problem's own gains. "Tracks": the run ends ok and
// |b − b_d| stays below `tol` over the last `tail` fraction of the horizon. Bisection assumes
// that tracking is lost once and for all as the deviation grows; a few deviations below the
// limit are re-run to check it (`monotone`).

#include <string>
#include <vector>

#include "src/problem.hpp"

namespace ftstune {

struct MarginSettings {
  Scheme scheme = Scheme::discrete;
  bool cvode = false;    // the CVODE plant (sampled-data) instead of the LGVI model
  double tol = 1e-2;     // m
  double tail = 0.2;     // fraction of the horizon
  int iterations = 24;   // bisection steps
  int threads = 1;
};

struct Margin {
  std::string deviation;     // e.g. "mass, heavier"
  std::string unit;          // of nominal and limit
  double nominal = 0;        // the model's value
  double limit = 0;          // the largest deviation found that still tracks
  double first_failing = 0;  // the smallest one found that does not
  double error_at_limit = 0; // final |b − b_d| at the limit (m)
  bool bounded = true;       // false: still tracking at the end of the search range
  bool monotone = true;      // the checks below the limit all tracked
};

/// Whether the problem's closed loop tracks (see above); the final position error in `error`.
bool tracks(const Problem& pb, const MarginSettings& s, double* error = nullptr);

/// The margins in a fixed order: mass heavier, lighter; inertia larger, smaller; delay; lag.
/// Throws InputError when the nominal problem does not track (no margin then).
std::vector<Margin> vehicle_margins(const Problem& pb, const MarginSettings& s);

}  // namespace ftstune
