#pragma once
// The paper's study as data: every (scheme, (Δt, T), coupling) of a problem, rolled out
// once on the LGVI model, and verified on that model and (optionally) on the CVODE plant.
// reproduce, verify and report all read these, so no rollout is run twice.

#include <string>
#include <vector>

#include "analysis.hpp"
#include "cvode_plant.hpp"
#include "increments.hpp"
#include "problem.hpp"
#include "rollout.hpp"

namespace ftstune {

/// One run of the paper's study, kept whole so reports can draw it.
struct StudyRun {
  Problem pb;
  Scheme scheme = Scheme::discrete;
  RolloutResult res;
  RolloutWorkspace<double> ws;
  RunSummary summary;
};

/// Every (scheme, (Δt, T), coupling) of the problem's study; progress on stderr unless quiet.
std::vector<StudyRun> run_study(const Problem& base, bool quiet);

/// A study run verified on one plant: "lgvi" (the study's own rollout) or "cvode"
/// (sampled-data, rolled out here).
struct VerifiedRun {
  const StudyRun* run = nullptr;
  std::string plant;
  RolloutResult res;
  RolloutWorkspace<double> cvode_ws;  // the CVODE rollout (plant "cvode" only)
  CvodeStats stats;
  VerifyRun verify;
  const RolloutWorkspace<double>& ws() const { return plant == "cvode" ? cvode_ws : run->ws; }
};

/// Each study run on the LGVI model and, if `cvode`, on the CVODE plant (in that order).
/// The result points into `study`, which must outlive it.
std::vector<VerifiedRun> verify_study(const std::vector<StudyRun>& study, bool cvode, bool quiet);

}  // namespace ftstune
