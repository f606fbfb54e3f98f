#pragma once
// Worst-case search (falsification): maximise an objective of the closed loop over a box
// of initial conditions — the initial attitude over all of SO(3) through a rotation
// vector r (R0 = exp(r^), |r_i| ≤ rotation_max about rotation_center), the angular
// velocity, the position and velocity errors — and a constant torque disturbance, with an
// NLopt global algorithm followed by a local polish. Random sampling with the same budget
// and seed is the baseline it must beat. A diverged or singular run is the worst outcome
// and scores above every finite objective. What it reports is the worst case found.

#include <string>
#include <vector>

#include "src/problem.hpp"

namespace ftstune::exec {
class Executor;
}

namespace ftstune {

enum class FalsifyObjective { dV_max, final_error, settling_time };
template <>
struct EnumNames<FalsifyObjective> {
  static constexpr std::pair<FalsifyObjective, const char*> list[] = {{FalsifyObjective::dV_max, "dV_max"},
                                                                      {FalsifyObjective::final_error, "final_error"},
                                                                      {FalsifyObjective::settling_time, "settling_time"}};
};

struct FalsifyBox {
  Vec3d rotation_center = Vec3d::Zero();
  double rotation_max = M_PI;   // rad, per component of r
  double omega_max = 1.0;       // rad/s
  double position_max = 1.0;    // m, error at t = 0
  double velocity_max = 0.5;    // m/s, error at t = 0
  double torque_max = 0.0;      // N m, constant disturbance (0: not searched)
};

struct FalsifySettings {
  Scheme scheme = Scheme::discrete;
  FalsifyObjective objective = FalsifyObjective::dV_max;
  std::string optimizer = "GN_CRS2_LM";
  std::string local = "LN_BOBYQA";
  long budget = 400;           // evaluations in all (global 80%, polish 20%)
  std::uint64_t seed = 1;
  FalsifyBox box;
};

struct FalsifyCase {
  double objective = 0;
  std::vector<double> x;  // the search variables
  Problem problem;        // the problem that replays it
  std::string status;     // the rollout's status
};

struct FalsifyResult {
  FalsifyCase search, random;               // worst found by the search / by random sampling
  long search_evaluations = 0, random_evaluations = 0;
  std::vector<double> search_best_so_far;   // per evaluation of the search
  std::string optimizer_status;
};

/// The problem for search variables x (12 or 15 of them, see FalsifyBox).
Problem falsify_problem(const Problem& pb, const FalsifySettings& s, const std::vector<double>& x);
/// The objective of one run (diverged/singular: 1e6 + fraction of the run completed ... see .cpp).
double falsify_objective(const Problem& pb, const FalsifySettings& s, std::string* status = nullptr);

/// The search and the baseline on one compute thread.
FalsifyResult falsify(const Problem& pb, const FalsifySettings& s);
/// The same result on `executor`'s threads or MPI ranks (collective under MPI; every process
/// gets the result): the search (one sequential task) beside the baseline, which is cut into
/// up to 15 tasks. The baseline draws `budget` points and keeps the first search_evaluations
/// of them, so the result does not depend on how the work was spread. Throws Interrupted,
/// exec::RankLost, InputError (a bad box or optimiser, on every process).
FalsifyResult falsify(const Problem& pb, const FalsifySettings& s, exec::Executor& executor);


}  // namespace ftstune
