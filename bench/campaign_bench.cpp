// campaign_bench: the campaign's overhead over bare rollouts, and its speed-up on threads
// Not a test: `cmake --build build --target campaign_bench`, then
//   build/campaign_bench PROBLEM [samples] [reps]
// prints, per configuration, the median and minimum wall time and the median CPU time over reps
// (configurations in turn within each rep, so load from other processes hits all alike):
//   bare        for i: draw(i), fly (the rollout and its summary) on one workspace
//   evaluate    for i: draw + fly + the CSV record (the sample function)
//   evaluate_group  the same in groups of 64 through CampaignModel::evaluate_group (SIMD lanes)
//   campaign T  run_campaign on exec::ThreadExecutor(T) into a fresh directory (fsync off and on;
//               and with the SIMD lane groups, fsync off)
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "campaign/model.hpp"
#include "campaign/store.hpp"
#include "cli/problem_file.hpp"

using namespace ftstune;
using namespace ftstune::campaign;

namespace {
double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
/// Wall and CPU seconds of each rep of one configuration.
struct Times {
  std::vector<double> wall, cpu;
  static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
  double median_wall() const { return median(wall); }
  double median_cpu() const { return median(cpu); }
  double min_wall() const { return *std::min_element(wall.begin(), wall.end()); }
};
void measure_once(Times& t, const std::function<void()>& f) {
  const double c0 = cpu_s();
  const auto t0 = std::chrono::steady_clock::now();
  f();
  t.wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  t.cpu.push_back(cpu_s() - c0);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: campaign_bench PROBLEM [samples] [reps]\n");
    return 2;
  }
  ProblemFile pf = load_problem_file(argv[1]);
  if (!pf.campaign) {
    std::fprintf(stderr, "campaign_bench: %s has no [campaign]\n", argv[1]);
    return 2;
  }
  const long n = argc > 2 ? std::atol(argv[2]) : 4000;
  const int reps = argc > 3 ? std::atoi(argv[3]) : 5;
  pf.campaign->samples = n;
  const CampaignModel model(pf.problem, *pf.campaign);
  const CampaignSpec spec = model.spec("bench", {});
  const std::string dir = (std::filesystem::temp_directory_path() / ("campaign-bench-" + std::to_string(getpid()))).string();
  std::printf("campaign_bench %s: %ld samples, %d reps, %s scheme, %g s horizon\n", argv[1], n, reps,
              to_string(pf.campaign->scheme), pf.problem.scenario.tf);
  double sink = 0;
  RolloutWorkspace<double> ws;
  struct Config {
    std::string name;
    std::function<void()> run;
    Times t;
  };
  std::vector<Config> configs;
  configs.push_back({"bare (draw + fly)", [&] {
                       for (long i = 0; i < n; ++i)
                         sink += model.fly(model.draw(static_cast<std::uint64_t>(i)), ws).summary.final_position_error;
                     }, {}});
  configs.push_back({"evaluate (+ record)", [&] {
                       for (long i = 0; i < n; ++i) sink += model.evaluate(static_cast<std::uint64_t>(i)).figures[0];
                     }, {}});
  std::vector<exec::Record> group(64);
  configs.push_back({"evaluate_group (SIMD lanes)", [&] {
                       for (long i = 0; i < n; i += 64) {
                         const long m = std::min(64L, n - i);
                         model.evaluate_group(static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(m), group.data());
                         sink += group[0].figures[0];
                       }
                     }, {}});
  for (bool durable : {false, true})
    for (int threads : {1, 2})
      configs.push_back({"campaign, " + std::to_string(threads) + " thread(s)" + (durable ? ", fsync" : ""), [&, durable, threads] {
                           std::filesystem::remove_all(dir);
                           exec::ThreadExecutor ex(threads);
                           CampaignOptions o;
                           o.durable = durable;
                           const CampaignResult r =
                               run_campaign(spec, [&](std::uint64_t i) { return model.evaluate(i); }, dir, ex, o);
                           if (!r.ok()) std::fprintf(stderr, "campaign_bench: %s\n", r.message.c_str());
                         }, {}});
  for (int threads : {1, 2})
    configs.push_back({"campaign, " + std::to_string(threads) + " thread(s), SIMD lanes", [&, threads] {
                         std::filesystem::remove_all(dir);
                         exec::ThreadExecutor ex(threads);
                         CampaignOptions o;
                         o.durable = false;
                         o.exec.group.width = static_cast<std::uint64_t>(model.group_width());
                         o.exec.group.run = [&](std::uint64_t b, std::uint64_t m, exec::Record* out) { model.evaluate_group(b, m, out); };
                         const CampaignResult r =
                             run_campaign(spec, [&](std::uint64_t i) { return model.evaluate(i); }, dir, ex, o);
                         if (!r.ok()) std::fprintf(stderr, "campaign_bench: %s\n", r.message.c_str());
                       }, {}});
  // round robin: a burst of load from other processes hits every configuration alike
  // CAMPAIGN_BENCH_ONLY=k: configuration k alone (0 bare, 1 evaluate, 2 evaluate_group, 3/4
  // campaign on 1/2 threads, 5/6 the same with fsync, 7/8 on 1/2 threads in SIMD lanes), e.g. under `perf stat -e instructions:u` (load-independent)
  if (const char* only = std::getenv("CAMPAIGN_BENCH_ONLY")) {
    const std::size_t k = static_cast<std::size_t>(std::atoi(only));
    if (k >= configs.size()) return 2;
    for (int r = 0; r < reps; ++r) measure_once(configs[k].t, configs[k].run);
    std::printf("  %-30s wall median %.3f s, CPU median %.3f s\n", configs[k].name.c_str(), configs[k].t.median_wall(),
                configs[k].t.median_cpu());
    std::filesystem::remove_all(dir);
    return sink == 12345.678 ? 1 : 0;
  }
  for (int r = 0; r < reps; ++r)
    for (Config& c : configs) measure_once(c.t, c.run);
  const Times& bare = configs[0].t;
  for (const Config& c : configs)
    std::printf("  %-30s wall median %.3f s (min %.3f), CPU median %.3f s: %+.1f %% wall, %+.1f %% CPU vs bare, %.0f samples/s\n",
                c.name.c_str(), c.t.median_wall(), c.t.min_wall(), c.t.median_cpu(),
                100 * (c.t.median_wall() / bare.median_wall() - 1), 100 * (c.t.median_cpu() / bare.median_cpu() - 1),
                n / c.t.median_wall());
  const Times &one = configs[3].t, &two = configs[4].t;
  std::printf("  2 threads vs 1 (no fsync): %.2fx on the wall-time medians; CPU %.3f vs %.3f s\n",
              one.median_wall() / two.median_wall(), two.median_cpu(), one.median_cpu());
  std::filesystem::remove_all(dir);
  return sink == 12345.678 ? 1 : 0;
}
