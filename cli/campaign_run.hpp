#pragma once
// The setup of ftstune campaign, shared by the command line (cli/cmd_campaign.cpp) and the
// Python module: the problem file with --samples / --seed applied, the sample function's
// model, the campaign's identity, the report that writes worst/ and figures/data/, and the
// store's options; so a campaign from Python writes the same directory, byte for byte.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "campaign/model.hpp"
#include "campaign/report.hpp"
#include "campaign/store.hpp"
#include "cli/problem_file.hpp"
#include "ftstune_version.hpp"

namespace ftstune {

inline constexpr const char* kCampaignProblemAttachment = "problem.toml";
inline constexpr const char* kCampaignFingerprint = "ftstune " FTSTUNE_VERSION " campaign";
// no path in it: a merge or a run elsewhere writes the same bytes
inline constexpr const char* kCampaignWorstHeader =
    "A sample of a campaign by ftstune " FTSTUNE_VERSION " (its problem: problem.toml in the campaign directory)";

/// The options of ftstune campaign that decide what is computed and written.
struct CampaignRequest {
  std::optional<long> samples;        // campaign.samples
  std::optional<std::int64_t> seed;   // campaign.seed
  std::string shard = "0/1";
  bool resume = false, durable = true;
  double manifest_interval_s = 1.0;
  bool lanes = true;                  // fly LGVI samples in SIMD lanes (same bytes as without)
  bool figures = true;                // draw figures/*.png while the directory is locked, before the
                                      // manifest says complete (draw_campaign_figures)
};

/// A campaign ready for run_campaign (the model and report live behind pointers: the
/// report and the options' finisher refer to them).
struct CampaignSetup {
  ProblemFile pf;  // with the request's samples and seed
  std::unique_ptr<campaign::CampaignModel> model;
  campaign::CampaignSpec spec;
  std::unique_ptr<campaign::CampaignReport> report;
  campaign::CampaignOptions options;  // shard, resume, durability, manifest interval, finisher, lane groups
  /// The figures gnuplot failed on when the finisher drew them (a complete campaign whose
  /// images failed exits 1, as report does).
  std::shared_ptr<int> figures_failed = std::make_shared<int>(0);
  const campaign::CampaignSettings& settings() const { return *pf.campaign; }
  /// The sample function (model->evaluate).
  exec::SampleFn sample_function() const;
  /// "SIMD lanes: 8" or "scalar rollouts": how the samples fly.
  std::string engine() const;
};

/// UsageError naming the rule: no [campaign] section, a malformed --shard, settings the
/// model refuses.
CampaignSetup prepare_campaign(ProblemFile pf, const CampaignRequest& a);

/// Throws UsageError when a campaign of `samples` that `finishes` (writes its summary: not a
/// shard) needs more memory than the machine has (about 56 bytes a sample).
void check_campaign_memory(std::uint64_t samples, bool finishes);

/// `report`'s finisher followed by the figures (when `figures`), counting gnuplot's failures
/// into `failed`: so a kill or signal while they are drawn leaves the manifest incomplete
/// (resume draws them again) and a second run waits for the lock until they are done.
campaign::Finisher finisher_with_figures(campaign::CampaignReport& report, bool durable, bool figures,
                                         std::shared_ptr<int> failed);

}  // namespace ftstune
