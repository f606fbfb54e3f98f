#pragma once
// What the records of a whole campaign add up to: failure counts with Clopper–Pearson bounds,
// quantiles and quantile functions of each figure; summary.json holds exactly this.

#include <cstdint>
#include <string>
#include <vector>

#include "campaign/spec.hpp"
#include "campaign/stats.hpp"

namespace ftstune::campaign {

struct CampaignSummary {
  std::uint64_t samples = 0, failed = 0;          ///< failed: samples with any criterion failed
  std::vector<std::uint64_t> failures;            ///< per criterion
  ProportionInterval failure_probability;         ///< failed / samples, Clopper–Pearson
  std::vector<ProportionInterval> criteria;       ///< per criterion
  std::vector<std::vector<double>> quantiles;     ///< per figure, per quantile level (NaN: no value)
  std::vector<std::uint64_t> nan_values;          ///< per figure: NaN values left out of its quantiles
  std::vector<double> cdf_levels;                 ///< 0, 1/200, ..., 1
  std::vector<std::vector<double>> cdf;           ///< per figure: its type-7 quantiles at cdf_levels
};
inline constexpr int kCdfPoints = 200;

/// The summary of the records of a whole campaign: per-criterion failure counts, the samples
/// with any failure, and each figure's values in index order.
CampaignSummary summarize_records(const SummarySpec& spec, std::uint64_t samples,
                                  const std::vector<std::uint64_t>& fail_counts, std::uint64_t failed,
                                  const std::vector<std::vector<double>>& figures);
/// summary.json: {samples, seed, passed, failures {overall, per criterion},
/// failure_probability {estimate, lower, upper, confidence}, criteria {name: interval},
/// quantile_method, quantile_levels, quantiles {figure: {nan, values}}}.
std::string summary_json(const CampaignSpec& spec, const CampaignSummary& summary);

}  // namespace ftstune::campaign
