#pragma once
// The population requirement of a tuning (failure_probability_upper): a small seeded campaign
// of the problem's [campaign] population flown at the candidate gains, and the upper end of
// the exact Clopper–Pearson interval of its failure probability.

#include "campaign/settings.hpp"
#include "src/problem.hpp"

namespace ftstune {

/// The upper Clopper–Pearson bound (at the campaign's confidence) of the failure probability
/// of `candidate` over samples 0 .. samples − 1 of the population `c` (its seed, criteria and
/// draws: the same samples at every candidate, so the figure is a function of the gains).
double failure_probability_upper(const Problem& candidate, const campaign::CampaignSettings& c, long samples,
                                 int threads);

/// Throws UsageError when the population's samples would fly in SIMD lanes and the
/// kernel cannot be had (e.g. $FTSTUNE_SIMD_ISA names no kernel this build and CPU run).
void check_population_lanes(const Problem& pb, const campaign::CampaignSettings& c);

}  // namespace ftstune
