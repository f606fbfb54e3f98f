// Campaigns: Clopper–Pearson against closed forms, values computed independently
// and the binomial tail identities; per-sample seeds by random access; the samplers' laws
// (Kolmogorov–Smirnov against the analytic CDFs); the executor and the store give the same
// records and files for any thread count, after a stop and a resume, and for shards merged;
// a sample's problem replays to the numbers of its record.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "exec/executor.hpp"
#include "campaign/model.hpp"
#include "campaign/samplers.hpp"
#include "campaign/stats.hpp"
#include "campaign/store.hpp"
#include "cli/problem_file.hpp"
#include "src/rollout.hpp"
#include "test_util.hpp"

using namespace ftstune;
using namespace ftstune::campaign;
namespace fs = std::filesystem;

namespace {

// P(X >= k) and P(X <= k) for X ~ Bin(n, p), summed term by term in long double: independent of
// Boost's incomplete beta.
long double binom_pmf(long n, long j, long double p) {
  const long double lc = std::lgamma((long double)n + 1) - std::lgamma((long double)j + 1) -
                         std::lgamma((long double)(n - j) + 1);
  return std::exp(lc + j * std::log(p) + (n - j) * std::log1p(-p));
}
long double tail_ge(long n, long k, long double p) {
  long double s = 0;
  for (long j = k; j <= n; ++j) s += binom_pmf(n, j, p);
  return s;
}
long double tail_le(long n, long k, long double p) {
  long double s = 0;
  for (long j = 0; j <= k; ++j) s += binom_pmf(n, j, p);
  return s;
}

/// The Kolmogorov–Smirnov statistic of `x` against the CDF F.
template <class F>
double ks(std::vector<double> x, F cdf) {
  std::sort(x.begin(), x.end());
  double d = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, std::abs(f - i / n), std::abs(f - (i + 1) / n)});
  }
  return d;
}
// α = 0.001 critical value of the one-sample KS test, large n: 1.95 / √n.
double ks_bound(std::size_t n) { return 1.95 / std::sqrt(static_cast<double>(n)); }

std::string tmpdir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("ftstune-campaign-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p.string();
}
std::map<std::string, std::string> tree(const std::string& dir) {
  std::map<std::string, std::string> t;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      std::ifstream in(e.path(), std::ios::binary);
      std::stringstream s;
      s << in.rdbuf();
      t[fs::relative(e.path(), dir).string()] = s.str();
    }
  return t;
}

/// The worked campaign, shortened (T = 1.5 s) so a test flies hundreds of samples quickly.
const CampaignModel& model() {
  static const CampaignModel m = [] {
    ProblemFile pf = load_problem_file(test::problem_path("paper-helix-campaign.toml"),
                                       {"scenario.tf=1.5", "campaign.criteria.track_by=1.5", "campaign.block_size=37"});
    REQUIRE(pf.campaign);
    pf.campaign->samples = 200;
    return CampaignModel(pf.problem, *pf.campaign);
  }();
  return m;
}
CampaignSpec spec() { return model().spec("test", {attachment("problem.toml", "x = 1\n")}); }
exec::SampleFn sample_fn() {
  return [](std::uint64_t i) { return model().evaluate(i); };
}
CampaignOptions quick() {
  CampaignOptions o;
  o.durable = false;
  o.manifest_interval_s = 0;
  o.exec.stop = nullptr;
  return o;
}

}  // namespace

TEST_CASE("Clopper-Pearson: 0 failures in 10^4 samples bounds p by 3.69e-4 (two-sided 95 %)", "[campaign]") {
  const ProportionInterval ci = clopper_pearson(0, 10000, 0.95);
  CHECK(ci.estimate == 0.0);
  CHECK(ci.lower == 0.0);
  CHECK(ci.upper == Approx(-std::expm1(std::log(0.025) / 10000)).epsilon(1e-12));  // (1 − p)^n = α/2
  CHECK(ci.upper > 3.688e-4);
  CHECK(ci.upper < 3.689e-4);
}

TEST_CASE("Clopper-Pearson: N failures of N mirror 0 of N", "[campaign]") {
  for (std::uint64_t n : {1ull, 7ull, 10000ull}) {
    const ProportionInterval all = clopper_pearson(n, n), none = clopper_pearson(0, n);
    CHECK(all.estimate == 1.0);
    CHECK(all.upper == 1.0);
    CHECK(all.lower == Approx(std::pow(0.025, 1.0 / static_cast<double>(n))).epsilon(1e-12));
    CHECK(all.lower == Approx(1.0 - none.upper).epsilon(1e-12));
  }
  CHECK(clopper_pearson(0, 1).upper == Approx(0.975).epsilon(1e-14));
}

TEST_CASE("Clopper-Pearson matches values computed independently (and R's binom.test)", "[campaign]") {
  // Bisection on the exact binomial tails in Python integers/floats (200 halvings):
  // 5/20: [0.0865714691, 0.491045872]; 1/10: [0.00252857854, 0.445016117]; 50/100: [0.39832113, 0.60167887].
  const ProportionInterval a = clopper_pearson(5, 20), b = clopper_pearson(1, 10), c = clopper_pearson(50, 100);
  CHECK(a.lower == Approx(0.0865714691).epsilon(1e-8));
  CHECK(a.upper == Approx(0.491045872).epsilon(1e-8));
  CHECK(b.lower == Approx(0.00252857854).epsilon(1e-8));
  CHECK(b.upper == Approx(0.445016117).epsilon(1e-8));
  CHECK(c.lower == Approx(0.39832113).epsilon(1e-7));
  CHECK(c.upper == Approx(0.60167887).epsilon(1e-7));
}

TEST_CASE("Clopper-Pearson bounds solve their binomial tail equations", "[campaign]") {
  struct Case {
    long k, n;
    double conf;
  };
  for (const Case& c : {Case{1, 10, 0.95}, Case{3, 1000, 0.95}, Case{17, 10000, 0.99}, Case{999, 1000, 0.9},
                        Case{2, 5, 0.5}}) {
    const ProportionInterval ci = clopper_pearson(c.k, c.n, c.conf);
    INFO("k = " << c.k << ", n = " << c.n);
    CHECK(static_cast<double>(tail_ge(c.n, c.k, ci.lower)) == Approx((1 - c.conf) / 2).epsilon(1e-9));
    CHECK(static_cast<double>(tail_le(c.n, c.k, ci.upper)) == Approx((1 - c.conf) / 2).epsilon(1e-9));
    CHECK(ci.lower < ci.estimate);
    CHECK(ci.estimate < ci.upper);
  }
  CHECK_THROWS_AS(clopper_pearson(0, 0), std::logic_error);
  CHECK_THROWS_AS(clopper_pearson(11, 10), std::logic_error);
  CHECK_THROWS_AS(clopper_pearson(1, 10, 1.0), std::logic_error);
}

TEST_CASE("Type-7 quantiles match R's quantile()", "[campaign]") {
  // R: quantile(1:10, c(0, .25, .5, .9, 1)) = 1, 3.25, 5.5, 9.1, 10
  const std::vector<double> q = quantiles_type7({10, 2, 3, 4, 5, 6, 7, 8, 9, 1}, {0, 0.25, 0.5, 0.9, 1});
  CHECK(q[0] == 1.0);
  CHECK(q[1] == 3.25);
  CHECK(q[2] == 5.5);
  CHECK(q[3] == Approx(9.1).epsilon(1e-15));
  CHECK(q[4] == 10.0);
  CHECK(quantiles_type7({std::nan(""), 2, 1}, {0, 1}) == std::vector<double>{1, 2});
  // infinities (diverged samples' errors) give infinite quantiles, never NaN (inf - inf)
  const double inf = HUGE_VAL;
  const std::vector<double> i = quantiles_type7({inf, inf, inf, 1}, {0, 0.25, 0.5, 1});
  CHECK(i[0] == 1.0);
  CHECK(i[1] == inf);  // between 1 and inf
  CHECK(i[2] == inf);
  CHECK(i[3] == inf);
  CHECK(quantiles_type7({-inf, 2, 3}, {0.25})[0] == -inf);
}

TEST_CASE("Sample seeds are SplitMix64's stream by random access", "[campaign]") {
  for (std::uint64_t s : {0ull, 1ull, 0xDEADBEEFull}) {
    std::uint64_t state = splitmix64_mix(s);
    for (std::uint64_t i = 0; i < 1000; ++i) {
      const std::uint64_t next = splitmix64(state);  // mix(state + γ)
      state += kSplitMix64Gamma;
      REQUIRE(sample_seed(s, i) == next);
    }
  }
  CHECK(sample_seed(1, 0) != sample_seed(2, 0));
}

TEST_CASE("Samplers follow their laws (KS against the analytic CDFs)", "[campaign]") {
  const std::size_t n = 20000;
  std::vector<double> ball_r, within_angle, so3_angle, rv_angle, rv_pi_angle;
  for (std::size_t i = 0; i < n; ++i) {
    CounterRng rng = sample_stream(sample_seed(7, i), 1);
    ball_r.push_back(uniform_in_ball(rng, 2.0).norm() / 2.0);
    within_angle.push_back(haar_rotation_within(rng, M_PI / 3).norm());
    rv_angle.push_back(rotation_vector_in_ball(rng, M_PI / 3).norm());
    rv_pi_angle.push_back(rotation_vector_in_ball(rng, M_PI).norm());
    const Eigen::Vector4d q = uniform_quaternion(rng);
    CHECK(q(0) >= 0);
    so3_angle.push_back(2 * std::acos(std::min(1.0, q(0))));
  }
  const double tm = M_PI / 3;
  CHECK(ks(ball_r, [](double r) { return r * r * r; }) < ks_bound(n));                        // r³
  CHECK(ks(rv_angle, [tm](double t) { return std::pow(t / tm, 3); }) < ks_bound(n));         // 3θ²/θm³
  CHECK(ks(so3_angle, [](double t) { return (t - std::sin(t)) / M_PI; }) < ks_bound(n));     // Haar
  CHECK(ks(within_angle, [tm](double t) { return (t - std::sin(t)) / (tm - std::sin(tm)); }) < ks_bound(n));
  // the test tells the laws apart: over all angles the Euclidean ball (3θ²/π³) is not Haar
  CHECK(ks(rv_pi_angle, [](double t) { return std::pow(t / M_PI, 3); }) < ks_bound(n));
  CHECK(ks(rv_pi_angle, [](double t) { return (t - std::sin(t)) / M_PI; }) > 5 * ks_bound(n));
}

TEST_CASE("A campaign's files are the same for 1, 2, 3 threads", "[campaign]") {
  const std::string d1 = tmpdir("t1"), d2 = tmpdir("t2"), d3 = tmpdir("t3");
  for (auto [dir, threads] : {std::pair{d1, 1}, std::pair{d2, 2}, std::pair{d3, 3}}) {
    exec::ThreadExecutor ex(threads);
    const CampaignResult r = run_campaign(spec(), sample_fn(), dir, ex, quick());
    INFO(r.message);
    REQUIRE(r.status == CampaignStatus::kComplete);
    CHECK(r.summary.samples == 200);
  }
  const auto t1 = tree(d1);
  CHECK(t1.count("samples.csv"));
  CHECK(t1.count("blocks/block-00000005.bin"));  // 200 = 5·37 + 15: the last block is partial
  CHECK(tree(d2) == t1);
  CHECK(tree(d3) == t1);
}

TEST_CASE("A stopped campaign resumed equals an uninterrupted one, shards merged too", "[campaign]") {
  const std::string ref = tmpdir("ref");
  {
    exec::ThreadExecutor ex(2);
    REQUIRE(run_campaign(spec(), sample_fn(), ref, ex, quick()).ok());
  }
  const auto want = tree(ref);
  // stop after about k samples, twice, then finish (with other thread counts)
  const std::string dir = tmpdir("resumed");
  std::uint64_t stops = 0;
  for (std::uint64_t k : {50ull, 120ull}) {
    exec::ThreadExecutor ex(static_cast<int>(1 + k % 2));
    CampaignOptions o = quick();
    o.resume = true;
    std::uint64_t seen = 0;
    o.on_progress = [&seen](std::uint64_t done, std::uint64_t, std::uint64_t) { seen = done; };
    o.exec.should_stop = [&seen, k] { return seen >= k - 30; };
    const CampaignResult r = run_campaign(spec(), sample_fn(), dir, ex, o);
    INFO(r.message);
    CHECK(r.status == CampaignStatus::kInterrupted);
    CHECK(r.samples_done < 200);
    stops += r.status == CampaignStatus::kInterrupted;
  }
  CHECK(stops == 2);
  CHECK_FALSE(fs::exists(fs::path(dir) / "samples.csv"));
  {
    exec::ThreadExecutor ex(3);
    CampaignOptions o = quick();
    o.resume = true;
    const CampaignResult r = run_campaign(spec(), sample_fn(), dir, ex, o);
    REQUIRE(r.status == CampaignStatus::kComplete);
    CHECK(r.samples_computed < 200);  // the blocks done before were kept, not recomputed
  }
  CHECK(tree(dir) == want);
  // three shards, merged in another order
  std::vector<std::string> dirs;
  for (std::uint64_t i = 0; i < 3; ++i) {
    exec::ThreadExecutor ex(1);
    CampaignOptions o = quick();
    o.shard = {i, 3};
    dirs.push_back(tmpdir("shard" + std::to_string(i)));
    REQUIRE(run_campaign(spec(), sample_fn(), dirs.back(), ex, o).status == CampaignStatus::kShardComplete);
  }
  std::reverse(dirs.begin(), dirs.end());
  const std::string merged = tmpdir("merged");
  REQUIRE(merge_campaigns(dirs, merged, false).status == CampaignStatus::kComplete);
  CHECK(tree(merged) == want);
  // a merge without one shard is refused, and writes no outputs
  const std::string partial = tmpdir("partial");
  CHECK(merge_campaigns({dirs[0], dirs[1]}, partial, false).status == CampaignStatus::kBadInput);
  CHECK_FALSE(fs::exists(fs::path(partial) / "samples.csv"));
}

TEST_CASE("A sample's problem replays to its record, draws depend on (seed, index) alone", "[campaign]") {
  const CampaignModel& m = model();
  for (std::uint64_t i : {0ull, 17ull, 199ull}) {
    const SampleDraw d = m.draw(i);
    const exec::Record r = m.evaluate(i);
    RolloutWorkspace<double> ws;
    ws.prepare(d.problem);
    const RolloutResult res = rollout(d.problem, m.settings().scheme, ws);
    const RunSummary s = summarize(d.problem, m.settings().scheme, res, ws, m.settings().criteria.track_tolerance);
    CHECK(s.final_position_error == r.figures[kFinalPositionError]);
    CHECK(s.final_attitude_error == r.figures[kFinalAttitudeError]);
    CHECK(s.total.dV_max == r.figures[kDVMax]);
    // the drawn attitude is within 60° and the mass within ±2 % of [vehicle].m = 4
    CHECK(attitude_error_angle(Mat3d(m.base().scenario.R0.transpose() * d.problem.scenario.R0)) <= M_PI / 3 + 1e-12);
    REQUIRE(d.problem.vehicle.m);
    CHECK(std::abs(*d.problem.vehicle.m / 4.0 - 1) <= 0.02);
    CHECK(m.draw(i).values == d.values);  // pure
  }
  CHECK(m.draw(3).values != m.draw(4).values);
}

TEST_CASE("SIMD lane groups give evaluate()'s records byte for byte, and the same campaign files", "[campaign]") {
  const CampaignModel& m = model();
  REQUIRE(m.group_width() >= 2);  // every x86-64 runs at least the SSE2 kernel
  // two time grids (the lanes of each grid fly together), failures among the samples
  ProblemFile pf = load_problem_file(test::problem_path("paper-helix-campaign.toml"),
                                     {"scenario.tf=1.5", "campaign.criteria.track_by=0.5",
                                      "campaign.grids=[[0.01, 1.5], [0.02, 1.0]]", "options.max_position_error=0.9"});
  pf.campaign->samples = 61;
  const CampaignModel two(pf.problem, *pf.campaign);
  for (const CampaignModel* model : {&m, &two}) {
    const std::uint64_t n = 61;
    std::vector<exec::Record> grouped(n);
    model->evaluate_group(0, n, grouped.data());
    long differing = 0, failed = 0;
    for (std::uint64_t i = 0; i < n; ++i) {
      const exec::Record one = model->evaluate(i);
      differing += one.row != grouped[i].row || one.fail_bits != grouped[i].fail_bits ||
                   std::memcmp(one.figures.data(), grouped[i].figures.data(), sizeof(double) * one.figures.size()) != 0;
      failed += one.fail_bits != 0;
      if (one.row != grouped[i].row && differing == 1) WARN("first differing sample " << i << ":\n" << one.row << "\n" << grouped[i].row);
    }
    CHECK(differing == 0);
    CHECK(failed > 0);
  }
  // off: every sample through the scalar rollout; the CVODE plant never flies in lanes
  CampaignModel off(pf.problem, *pf.campaign);
  off.set_lanes(false);
  CHECK(off.group_width() == 0);
  pf.campaign->plant = CampaignPlant::cvode;
  CHECK(CampaignModel(pf.problem, *pf.campaign).group_width() == 0);
  // a campaign run with groups on 2 threads writes the files of the plain 1-thread run
  const std::string plain = tmpdir("lanes-plain"), lanes = tmpdir("lanes-groups");
  {
    exec::ThreadExecutor ex(1);
    REQUIRE(run_campaign(spec(), sample_fn(), plain, ex, quick()).status == CampaignStatus::kComplete);
  }
  {
    exec::ThreadExecutor ex(2);
    CampaignOptions o = quick();
    o.exec.group.width = static_cast<std::uint64_t>(m.group_width());
    o.exec.group.run = [&m](std::uint64_t b, std::uint64_t k, exec::Record* out) { m.evaluate_group(b, k, out); };
    REQUIRE(run_campaign(spec(), sample_fn(), lanes, ex, o).status == CampaignStatus::kComplete);
  }
  CHECK(tree(lanes) == tree(plain));
}

TEST_CASE("The executor's groups: a group that throws is evaluated index by index", "[campaign]") {
  auto rec = [](std::uint64_t i) {
    exec::Record r;
    r.row = std::to_string(i * i);
    return r;
  };
  const exec::SampleFn f = [&](std::uint64_t i) {
    if (i == 53) throw std::runtime_error("f fails at 53");
    return rec(i);
  };
  std::atomic<int> groups{0};
  exec::ExecOptions o;
  o.stop = nullptr;
  o.chunk = 16;
  o.group.width = 4;
  o.group.run = [&](std::uint64_t b, std::uint64_t n, exec::Record* out) {
    ++groups;
    if (b <= 41 && 41 < b + n) throw std::runtime_error("the group fails where f does not");
    if (b <= 53 && 53 < b + n) throw std::runtime_error("the group fails where f does");
    for (std::uint64_t j = 0; j < n; ++j) out[j] = rec(b + j);
  };
  for (int threads : {1, 3}) {
    exec::ThreadExecutor ex(threads);
    std::vector<std::string> got;
    const exec::ExecResult r = ex.run({{0, 50}}, f, [&](std::uint64_t, exec::Record&& x) { got.push_back(x.row); }, o);
    REQUIRE(r.ok());
    REQUIRE(got.size() == 50);
    for (std::uint64_t i = 0; i < 50; ++i) CHECK(got[i] == rec(i).row);  // 40..43 from f, the rest from groups
    got.clear();
    const exec::ExecResult bad = ex.run({{0, 70}}, f, [&](std::uint64_t, exec::Record&& x) { got.push_back(x.row); }, o);
    CHECK(bad.status == exec::ExecStatus::kSampleFailed);
    CHECK(bad.failed_index == 53);
    CHECK(got.size() == 53);
  }
  CHECK(groups > 0);
}
