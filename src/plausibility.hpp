#pragma once
// Warnings for a problem that is legal but physically implausible (a unit slip: deg/s for
// rad/s, grams for kilograms, ms for s): each names the key and says what looks wrong. The CLI
// prints them and puts them in every JSON record; --strict makes them an error (exit 2).

#include <string>
#include <vector>

#include "src/problem.hpp"

namespace ftstune {

struct PlausibilityWarning {
  std::string key, message;
};

inline constexpr double kMaxInitialRate = 20.0;         // rad/s (over it: deg/s?)
inline constexpr double kMaxInitialAcceleration = 5.0;  // g of commanded acceleration at t = 0
inline constexpr double kMinGyrationRadius = 0.01, kMaxGyrationRadius = 3.0;  // m: sqrt(J_ii / m)
inline constexpr double kSlowStep = 0.05;               // s: over it with a fast reference
inline constexpr double kVerySlowStep = 0.5;            // s: over it, whatever the reference

/// The problem's warnings, in key order (empty: nothing implausible found).
std::vector<PlausibilityWarning> plausibility_warnings(const Problem& pb);

}  // namespace ftstune
