// campaign_bench: the campaign's overhead over bare rollouts, and its speed-up on threads
// (issue 13). Not a test: `cmake --build build --target campaign_bench`, then
//   build/campaign_bench PROBLEM [samples] [reps]
// prints, per configuration, the minimum and median wall time over reps and the CPU time:
//   bare        for i: draw(i), fly (the rollout and its summary) on one workspace
//   evaluate    for i: draw + fly + the CSV record (the sample function)
//   campaign T  run_campaign on ThreadExecutor(T) into a fresh directory (fsync off and on)
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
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
struct Times {
  double min_wall = 1e300, median_wall = 0, min_cpu = 1e300;
};
Times measure(int reps, const std::function<void()>& f) {
  std::vector<double> w;
  Times t;
  for (int r = 0; r < reps; ++r) {
    const double c0 = cpu_s();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    w.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    t.min_cpu = std::min(t.min_cpu, cpu_s() - c0);
  }
  std::sort(w.begin(), w.end());
  t.min_wall = w.front();
  t.median_wall = w[w.size() / 2];
  return t;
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
  const Times bare = measure(reps, [&] {
    for (long i = 0; i < n; ++i) sink += model.fly(model.draw(static_cast<std::uint64_t>(i)), ws).summary.final_position_error;
  });
  const Times eval = measure(reps, [&] {
    for (long i = 0; i < n; ++i) sink += model.evaluate(static_cast<std::uint64_t>(i)).figures[0];
  });
  auto print = [&](const char* what, const Times& t) {
    std::printf("  %-26s wall min %.3f s (median %.3f), CPU %.3f s, %+.1f %% wall vs bare, %.0f samples/s\n", what,
                t.min_wall, t.median_wall, t.min_cpu, 100 * (t.min_wall / bare.min_wall - 1), n / t.min_wall);
  };
  print("bare (draw + fly)", bare);
  print("evaluate (+ record)", eval);
  for (bool durable : {false, true})
    for (int threads : {1, 2}) {
      const Times t = measure(reps, [&] {
        std::filesystem::remove_all(dir);
        ThreadExecutor ex(threads);
        CampaignOptions o;
        o.durable = durable;
        const CampaignResult r = run_campaign(spec, [&](std::uint64_t i) { return model.evaluate(i); }, dir, ex, o);
        if (!r.ok()) std::fprintf(stderr, "campaign_bench: %s\n", r.message.c_str());
      });
      const std::string what = "campaign, " + std::to_string(threads) + " thread(s)" + (durable ? ", fsync" : "");
      print(what.c_str(), t);
    }
  std::filesystem::remove_all(dir);
  return sink == 12345.678 ? 1 : 0;
}
