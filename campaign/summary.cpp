#include "campaign/summary.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace ftstune::campaign {

CampaignSummary summarize_records(const SummarySpec& ss, std::uint64_t samples,
                                  const std::vector<std::uint64_t>& fail_counts, std::uint64_t failed,
                                  const std::vector<std::vector<double>>& figures) {
  CampaignSummary out;
  out.samples = samples;
  out.failed = failed;
  out.failures = fail_counts;
  out.failure_probability = clopper_pearson(failed, samples, ss.confidence);
  for (std::uint64_t k : fail_counts) out.criteria.push_back(clopper_pearson(k, samples, ss.confidence));
  for (int i = 0; i <= kCdfPoints; ++i) out.cdf_levels.push_back(static_cast<double>(i) / kCdfPoints);
  for (const std::vector<double>& values : figures) {
    std::vector<double> sorted;
    sorted.reserve(values.size());
    for (double x : values)
      if (!std::isnan(x)) sorted.push_back(x);
    std::sort(sorted.begin(), sorted.end());
    out.nan_values.push_back(values.size() - sorted.size());
    std::vector<double> q, cdf;
    for (double p : ss.quantile_levels) q.push_back(sorted.empty() ? NAN : quantile_type7_sorted(sorted, p));
    for (double p : out.cdf_levels) cdf.push_back(sorted.empty() ? NAN : quantile_type7_sorted(sorted, p));
    out.quantiles.push_back(std::move(q));
    out.cdf.push_back(std::move(cdf));
  }
  return out;
}

std::string summary_json(const CampaignSpec& spec, const CampaignSummary& sum) {
  using Json = nlohmann::ordered_json;
  const SummarySpec& ss = spec.summary;
  auto interval = [](const ProportionInterval& p) {
    return Json{{"estimate", p.estimate}, {"lower", p.lower}, {"upper", p.upper}, {"confidence", p.confidence}};
  };
  Json j;
  j["samples"] = sum.samples;
  j["seed"] = spec.seed;
  j["passed"] = sum.samples - sum.failed;
  Json failures{{"overall", sum.failed}};
  for (std::size_t c = 0; c < ss.criteria.size(); ++c) failures[ss.criteria[c]] = sum.failures[c];
  j["failures"] = failures;
  j["failure_probability"] = interval(sum.failure_probability);
  Json criteria = Json::object();
  for (std::size_t c = 0; c < ss.criteria.size(); ++c) criteria[ss.criteria[c]] = interval(sum.criteria[c]);
  j["criteria"] = criteria;
  j["quantile_method"] = "type 7 (linear interpolation, h = (n-1)p); NaN values dropped";
  j["quantile_levels"] = ss.quantile_levels;
  Json quantiles = Json::object();
  for (std::size_t k = 0; k < ss.figures.size(); ++k) {
    Json values = Json::array();
    for (double q : sum.quantiles[k]) values.push_back(std::isfinite(q) ? Json(q) : Json(nullptr));
    quantiles[ss.figures[k]] = Json{{"nan", sum.nan_values[k]}, {"values", values}};
  }
  j["quantiles"] = quantiles;
  return j.dump(2) + "\n";
}

}  // namespace ftstune::campaign
