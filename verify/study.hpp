#pragma once
// The paper's study as data: every (scheme, (Δt, T), coupling) of a problem, rolled out
// once on the LGVI model, and verified on that model and (optionally) on the CVODE plant.
// reproduce, verify and report all read these, so no rollout is run twice.

#include <optional>
#include <string>
#include <vector>

#include "src/cvode_plant.hpp"
#include "src/problem.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "verify/analysis.hpp"
#include "verify/basin.hpp"

namespace ftstune {

/// The LGVI rollout of one case of the study, kept whole so reports can draw it.
struct StudyRollout {
  Problem pb;  // the base problem on this case's grid and coupling
  Scheme scheme = Scheme::discrete;
  RolloutResult res;
  RolloutWorkspace<double> ws;
  RunSummary summary;
};

/// Every (scheme, (Δt, T), coupling) of the problem's study; progress on stderr unless quiet.
std::vector<StudyRollout> run_study(const Problem& base, bool quiet);

/// A study rollout verified on one plant: "lgvi" (the study's own rollout) or "cvode"
/// (sampled-data, rolled out here).
struct StudyVerification {
  const StudyRollout* run = nullptr;
  std::string plant;
  RolloutResult res;
  RolloutWorkspace<double> cvode_ws;  // the CVODE rollout (plant "cvode" only)
  CvodeStats stats;
  RunVerification verify;
  std::optional<AttitudeBasin> basin;  // convergence over SO(3) (LGVI plant, when sampled)
  const RolloutWorkspace<double>& ws() const { return plant == "cvode" ? cvode_ws : run->ws; }
};

/// Each study rollout on the LGVI model and, if `cvode`, on the CVODE plant (in that order);
/// with `sampling` (count > 0), each LGVI case also from sampling->count Haar-uniform initial
/// attitudes. The result points into `study`, which must outlive it.
std::vector<StudyVerification> verify_study(const std::vector<StudyRollout>& study, bool cvode, bool quiet,
                                            const AttitudeSampling* sampling = nullptr);

}  // namespace ftstune
