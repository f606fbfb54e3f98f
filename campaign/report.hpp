#pragma once
// The outputs of a complete campaign beyond samples.csv and summary.json, computed from its
// records in index order (so they are the same bytes for any thread count, rank count or
// sharding):
//   worst/rank-RR-sample-I.toml  the k worst samples as problem files (simulate replays them
//                                to the numbers of samples.csv), worst/index.csv listing them
//   figures/data/cdf.csv         the empirical quantile function of each figure (201 levels)
//   figures/data/failures_P.csv  failures binned over the initial attitude angle and each
//                                sampled parameter P, with Clopper–Pearson intervals per bin
// The gnuplot scripts that draw them belong to the command line (cli/figures.hpp).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "campaign/model.hpp"
#include "campaign/store.hpp"

namespace ftstune::campaign {

/// A parameter the failures are binned over: its column name, label and bin range.
struct FailureAxis {
  std::string name, label;
  double lo = 0, hi = 1;
  std::function<double(const SampleDraw&)> value;
};

class CampaignReport {
 public:
  /// `header` lines become comments at the top of each worst-case problem file.
  explicit CampaignReport(const CampaignModel& model, std::vector<std::string> header = {});

  /// Takes the records in index order (a Finisher's `record`).
  void add(std::uint64_t index, const exec::Record& record);
  /// Writes worst/ and figures/data/ into `dir` (removing what an earlier finalisation
  /// wrote there); throws FileError. A Finisher's `write`.
  void write(const std::string& dir, const CampaignSummary& summary, bool durable) const;
  /// Both, as a Finisher for run_campaign and merge_campaigns.
  Finisher finisher(bool durable);

  const std::vector<FailureAxis>& axes() const { return axes_; }
  static constexpr int kBins = 20;

  struct Worst {
    std::uint64_t index = 0, fail_bits = 0;
    double key = 0;  // the worst_by figure (NaN ranked worst)
  };
  /// The k worst so far, worst first.
  std::vector<Worst> worst() const;

 private:
  const CampaignModel& model_;
  std::vector<std::string> header_;
  std::vector<FailureAxis> axes_;
  std::vector<std::vector<std::uint64_t>> samples_, failures_;  // per axis, per bin
  std::vector<Worst> worst_;                                    // a bounded candidate list
};

/// True when `a` is worse than `b`: failing before passing, then the larger key (NaN the
/// largest), then the smaller index.
bool worse(const CampaignReport::Worst& a, const CampaignReport::Worst& b);

}  // namespace ftstune::campaign
