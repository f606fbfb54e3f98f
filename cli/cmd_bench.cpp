// ftstune bench: time the problem's rollout (median per rollout and per step, heap
// allocations in the loop), the CVODE plant, or the tuning cost.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/alloc_counter.hpp"
#include "cli/command.hpp"
#include "cli/format.hpp"
#include "src/cvode_plant.hpp"
#include "src/rollout.hpp"
#include "tuning/params.hpp"
#include "tuning/tuner.hpp"

namespace ftstune {
namespace {

struct BenchArgs {
  ProblemArgs problem;
  std::string scheme = "discrete";
  std::string plant = "lgvi";
  int repeats = 200;
  bool cost = false;  // time the tuning cost instead (needs [tune])
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int bench_cost(const Problem& pb, const TuneSpec& spec, int repeats) {
  const std::vector<double> u = initial_variables(pb, spec);
  std::cout << "problem " << pb.source << ": tuning cost over " << tuning_scenarios(pb, spec).size() << " scenario(s)\n";
  double rate[3] = {0, 0, 0};
  for (int threads : {1, 2}) {
    CostEvaluator ev(pb, spec, threads);
    for (int i = 0; i < 3; ++i) ev.evaluate(u);
    const int n = std::max(10, repeats / 4);
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) ev.evaluate(u);
    rate[threads] = n / seconds_since(t0);
    std::cout << "  " << threads << " thread(s): " << fixed(rate[threads], 1) << " cost evaluations/s\n";
  }
  double c = 0;
  std::vector<double> g;
  auto time_of = [&](bool jet) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 5; ++i) jet ? least_squares_cost_gradient(pb, spec, u, c, g) : least_squares_cost(pb, spec, u, c);
    return seconds_since(t0) / 5;
  };
  const double td = time_of(false), tj = time_of(true);
  std::cout << "  least-squares residuals: double " << fixed(1e3 * td, 2) << " ms, Jet<double,4> with the Jacobian of "
            << u.size() << " parameters " << fixed(1e3 * tj, 2) << " ms (" << fixed(tj / td, 1) << "x)\n";
  char line[160];
  std::snprintf(line, sizeof line, "cost_evals_per_s_1t=%.1f cost_evals_per_s_2t=%.1f jet_over_double=%.1f", rate[1],
                rate[2], tj / td);
  std::cout << line << "\n";
  return 0;
}

int bench_cvode(const Problem& pb, Scheme scheme, int repeats) {
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  CvodeStats st;
  RolloutResult res;
  std::vector<double> ms;
  for (int i = 0; i < std::min(repeats, 20) + 2; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    res = rollout_cvode(pb, scheme, CvodeMode::sampled, ws, st);
    if (i >= 2) ms.push_back(1e3 * seconds_since(t0));
  }
  std::sort(ms.begin(), ms.end());
  const double median = ms[ms.size() / 2];
  std::cout << "problem " << pb.source << ", scheme " << to_string(scheme) << ", CVODE sampled-data ("
            << to_string(pb.cvode.method) << ", rtol " << pb.cvode.rtol << "), dt " << pb.scenario.dt << ", T "
            << pb.scenario.tf << ", status " << to_string(res.status) << "\n"
            << ms.size() << " timed runs after 2 warm-up runs: median " << fixed(median, 2) << " ms, min "
            << fixed(ms.front(), 2) << " ms\n";
  char line[200];
  std::snprintf(line, sizeof line, "cvode_run_ms=%.2f steps=%ld rhs_evals=%ld restarts=%ld", median, st.steps,
                st.rhs_evals, st.restarts);
  std::cout << line << "\n";
  return res.ok() ? 0 : 1;
}

int bench_rollout(const Problem& pb, Scheme scheme, int repeats) {
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  RolloutResult res;
  for (int i = 0; i < 5; ++i) res = rollout(pb, scheme, ws);
  std::vector<double> us;
  us.reserve(static_cast<size_t>(repeats));
  const std::uint64_t alloc0 = heap_allocations();
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    res = rollout(pb, scheme, ws);
    us.push_back(1e6 * seconds_since(t0));
  }
  const std::uint64_t allocs = heap_allocations() - alloc0;
  std::sort(us.begin(), us.end());
  const double median = us[us.size() / 2];
  const long steps = std::max<long>(1, res.rows);
  const double per_step_allocs = static_cast<double>(allocs) / (static_cast<double>(repeats) * steps);
  std::cout << "problem " << pb.source << ", scheme " << to_string(scheme) << ", "
            << to_string(pb.options.desired_attitude) << " desired attitude, " << ws.steps << " steps, status "
            << to_string(res.status) << "\n"
            << repeats << " timed rollouts after 5 warm-up runs: median " << fixed(median, 1) << " us, min "
            << fixed(us.front(), 1) << " us, max " << fixed(us.back(), 1) << " us\n"
            << "heap allocations inside the timed rollouts: " << allocs << "\n";
  char line[160];
  std::snprintf(line, sizeof line, "rollout_us=%.1f step_ns=%.1f allocations_per_step=%g", median,
                1000.0 * median / steps, per_step_allocs);
  std::cout << line << "\n";
  return 0;
}

int run(const BenchArgs& a) {
  const ProblemFile pf = load_problem_file(a.problem);
  Scheme scheme;
  from_string(a.scheme, scheme);
  if (a.cost) {
    if (!pf.tune) throw UsageError(pf.problem.source + ": --cost needs a [tune] section");
    return bench_cost(pf.problem, *pf.tune, a.repeats);
  }
  if (a.plant == "cvode") return bench_cvode(pf.problem, scheme, a.repeats);
  return bench_rollout(pf.problem, scheme, a.repeats);
}

}  // namespace

void add_bench(CLI::App& app, Commands& c) {
  auto a = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "time the problem's rollout and count heap allocations");
  add_problem_options(cmd, a->problem, true);
  cmd->add_option("--scheme", a->scheme, "discrete | continuous")->check(CLI::IsMember(enum_choices<Scheme>()));
  cmd->add_option("--plant", a->plant, "lgvi | cvode (sampled-data, the problem's [cvode] settings)")
      ->check(CLI::IsMember({"lgvi", "cvode"}));
  cmd->add_flag("--cost", a->cost,
                "time the tuning cost of the problem's [tune]: evaluations/s on 1 and 2 threads, Jet vs double");
  cmd->add_option("--repeats", a->repeats, "timed rollouts (after 5 warm-up runs)")->check(integer_in(1, 10000000));
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
