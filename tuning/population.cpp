#include "tuning/population.hpp"

#include <algorithm>
#include <atomic>
#include <vector>

#include "campaign/model.hpp"
#include "campaign/stats.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {

double failure_probability_upper(const Problem& candidate, const campaign::CampaignSettings& c, long samples,
                                 int threads) {
  campaign::CampaignSettings s = c;
  s.samples = samples;
  campaign::CampaignModel model(candidate, s);
  model.set_lanes(true);  // throws (UsageError) where the lanes' kernel cannot be had
  std::atomic<long> failed{0};
  ThreadPool pool(threads);
  // groups of W samples in SIMD lanes where they can fly so (the records are evaluate()'s)
  const long W = std::max(1, model.group_width());
  pool.parallel_for(static_cast<int>((samples + W - 1) / W), [&](int g) {
    const auto begin = static_cast<std::uint64_t>(g) * static_cast<std::uint64_t>(W);
    const auto n = static_cast<std::uint64_t>(std::min<long>(W, samples - static_cast<long>(begin)));
    std::vector<exec::Record> records(static_cast<std::size_t>(n));
    model.evaluate_group(begin, n, records.data());
    for (const exec::Record& r : records) failed += r.fail_bits != 0;
  });
  return campaign::clopper_pearson(static_cast<std::uint64_t>(failed.load()), static_cast<std::uint64_t>(samples),
                                   s.confidence)
      .upper;
}

void check_population_lanes(const Problem& pb, const campaign::CampaignSettings& c) {
  campaign::CampaignModel(pb, c).set_lanes(true);
}

}  // namespace ftstune
