#include "tuning/population.hpp"

#include <atomic>

#include "campaign/model.hpp"
#include "campaign/stats.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {

double failure_probability_upper(const Problem& candidate, const campaign::CampaignSettings& c, long samples,
                                 int threads) {
  campaign::CampaignSettings s = c;
  s.samples = samples;
  const campaign::CampaignModel model(candidate, s);
  std::atomic<long> failed{0};
  ThreadPool pool(threads);
  pool.parallel_for(static_cast<int>(samples), [&](int i) {
    if (model.evaluate(static_cast<std::uint64_t>(i)).fail_bits != 0) ++failed;
  });
  return campaign::clopper_pearson(static_cast<std::uint64_t>(failed.load()), static_cast<std::uint64_t>(samples),
                                   s.confidence)
      .upper;
}

}  // namespace ftstune
