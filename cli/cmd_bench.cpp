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
#include "cli/table.hpp"
#include "batch/engine.hpp"
#include "src/thread_pool.hpp"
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
  bool batch = false;  // scalar vs batch (SIMD lanes) vs threads, rollouts/s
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
  // the rollout as costs fly it (tuning, campaigns, falsify: V_ct not recorded), in turn with
  // the full one so that the machine's load hits both alike
  ClosedLoopModel<double> cost_model = closed_loop_model(pb, scheme);
  cost_model.record_V_ct = false;
  const bool cost_differs = !cost_model.records_V_ct();
  const RigidBodyState<double> x0 = initial_state<double>(pb);
  std::vector<double> us, cost_us;
  us.reserve(static_cast<size_t>(repeats));
  cost_us.reserve(static_cast<size_t>(repeats));
  const std::uint64_t alloc0 = heap_allocations();
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    res = rollout(pb, scheme, ws);
    us.push_back(1e6 * seconds_since(t0));
    if (cost_differs) {
      const auto t1 = std::chrono::steady_clock::now();
      rollout<double>(cost_model, x0, ws);
      cost_us.push_back(1e6 * seconds_since(t1));
    }
  }
  const std::uint64_t allocs = heap_allocations() - alloc0;
  std::sort(us.begin(), us.end());
  std::sort(cost_us.begin(), cost_us.end());
  const double median = us[us.size() / 2];
  const long steps = std::max<long>(1, res.rows);
  const double per_step_allocs = static_cast<double>(allocs) / (static_cast<double>(repeats) * steps);
  std::cout << "problem " << pb.source << ", scheme " << to_string(scheme) << ", "
            << to_string(pb.options.desired_attitude) << " desired attitude, " << ws.steps << " steps, status "
            << to_string(res.status) << "\n"
            << repeats << " timed rollouts after 5 warm-up runs: median " << fixed(median, 1) << " us, min "
            << fixed(us.front(), 1) << " us, max " << fixed(us.back(), 1) << " us\n"
            << "heap allocations inside the timed rollouts: " << allocs << "\n";
  if (cost_differs)
    std::cout << "as costs fly it (tuning, campaigns, falsify: V_ct not recorded): median "
              << fixed(cost_us[cost_us.size() / 2], 1) << " us (" << fixed(1000.0 * cost_us[cost_us.size() / 2] / std::max<long>(1, res.rows), 1)
              << " ns/step), least " << fixed(cost_us.front(), 1) << " us\n";
  char line[160];
  std::snprintf(line, sizeof line, "rollout_us=%.1f step_ns=%.1f allocations_per_step=%g", median,
                1000.0 * median / steps, per_step_allocs);
  std::cout << line << "\n";
  return 0;
}

/// One configuration of bench --batch: a rollout engine (batch/engine.hpp: what campaigns,
/// tuning and Python fly through; the scalar ones with lanes off) and its block rates.
struct BatchConfig {
  std::string name;
  std::unique_ptr<batch::RolloutEngine> engine;
  std::vector<double> rates;
  std::uint64_t allocs = 0;
};

/// bench --batch's table and its last line (medians of the block rates).
void print_batch_table(const Problem& pb, Scheme scheme, const std::vector<batch::Isa>& isas,
                       const std::vector<BatchConfig>& configs, int rounds, int block, int W, long failed) {
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::cout << "problem " << pb.source << ", scheme " << to_string(scheme) << ", " << to_string(pb.options.desired_attitude)
            << " desired attitude, " << pb.steps() << " steps; " << rounds << " rounds of " << block
            << " rollouts per configuration (b0 +- 1 mm, seed 42), medians; SIMD kernels on this CPU:";
  for (batch::Isa i : isas) std::cout << " " << to_string(i);
  std::cout << " (widest: " << W << " lanes of double)\n";
  const double scalar = median(configs[0].rates);
  const TextTable t({Column::left_aligned("configuration", 30), Column::right_aligned("rollouts/s", 11),
                     Column::right_aligned("ns/rollout-step", 15), Column::right_aligned("vs scalar", 9),
                     Column::right_aligned("allocations", 11)});
  std::cout << t.header();
  for (const BatchConfig& c : configs) {
    const double m = median(c.rates);
    std::cout << t.row({c.name, fixed(m, 1), fixed(1e9 / (m * (pb.steps() + 1)), 1), fixed(m / scalar, 2),
                        std::to_string(c.allocs)});
  }
  if (failed) std::cout << "note: " << failed << " rollouts did not end ok\n";
  const double batch_rate = median(configs[isas.size()].rates);
  char line[200];
  std::snprintf(line, sizeof line, "scalar_rollouts_per_s=%.1f batch_rollouts_per_s=%.1f speedup=%.2f lanes=%d", scalar,
                batch_rate, batch_rate / scalar, W);
  std::cout << line << "\n";
}

/// Rollouts/s of the scalar rollout, of the batch rollout on every kernel this CPU runs (exact
/// and, on the widest, fast math), and of both on 2 threads; samples: the problem's initial
/// state with b0 moved by up to ±1 mm (fixed seed), all in the same run, interleaved in blocks
/// so that the machine's drift hits every configuration alike; medians of the block rates.
int bench_batch(const Problem& pb, Scheme scheme, int repeats) {
  const std::vector<batch::Isa> isas = batch::available_isas();
  if (isas.empty()) throw UsageError("bench --batch: no SIMD kernel of this build runs on this CPU");
  std::vector<BatchConfig> configs;
  auto add = [&](const std::string& name, int threads, const char* isa, batch::BatchMath math) {
    batch::EngineOptions o;
    o.lanes = isa != nullptr;
    if (isa) o.batch.isa = isa;
    o.batch.math = math;
    o.threads = threads;
    configs.push_back({name, std::make_unique<batch::RolloutEngine>(scheme, o), {}, 0});
  };
  add("scalar", 1, nullptr, batch::BatchMath::exact);
  for (batch::Isa i : isas) add(std::string("batch ") + to_string(i) + " exact", 1, to_string(i), batch::BatchMath::exact);
  const char* best = to_string(isas.back());
  add(std::string("batch ") + best + " fast", 1, best, batch::BatchMath::fast);
  add("scalar, 2 threads", 2, nullptr, batch::BatchMath::exact);
  add(std::string("batch ") + best + " exact, 2 threads", 2, best, batch::BatchMath::exact);
  const int W = configs[isas.size()].engine->lanes();

  // samples: fixed seed, b0 ± 1 mm, one problem each
  const int block = 8 * W;  // rollouts per timed block (a multiple of every lane count)
  std::vector<Problem> runs(static_cast<size_t>(block), pb);
  std::uint64_t s = 42;
  for (Problem& p : runs)
    for (int i = 0; i < 3; ++i) {
      s = Disturbance::splitmix64(s);
      p.scenario.b0(i) += 1e-3 * (2.0 * static_cast<double>(s >> 11) * 0x1.0p-53 - 1.0);
    }
  std::vector<const Problem*> ptr;
  for (const Problem& p : runs) ptr.push_back(&p);
  std::vector<RolloutResult> res(static_cast<size_t>(block));
  long failed = 0;
  auto run_block = [&](BatchConfig& c) {
    const std::uint64_t a0 = heap_allocations();
    const auto t0 = std::chrono::steady_clock::now();
    c.engine->fly(ptr.data(), ptr.size(), res.data());  // (2 threads: the pool's std::function may allocate: counted)
    const double dt = seconds_since(t0);
    c.allocs += heap_allocations() - a0;
    c.rates.push_back(block / dt);
    for (const RolloutResult& r : res) failed += !r.ok();
  };
  for (BatchConfig& c : configs) run_block(c);  // warm-up
  const int rounds = std::max(3, repeats / block);
  for (BatchConfig& c : configs) c.rates.clear(), c.rates.reserve(static_cast<size_t>(rounds)), c.allocs = 0;
  for (int r = 0; r < rounds; ++r)
    for (BatchConfig& c : configs) run_block(c);
  print_batch_table(pb, scheme, isas, configs, rounds, block, W, failed);
  return 0;
}

int run(const BenchArgs& a) {
  const ProblemFile pf = load_problem_file(a.problem);
  Scheme scheme = Scheme::discrete;
  from_string(a.scheme, scheme);  // checked by the option's validator
  if (a.cost) {
    if (!pf.tune) throw UsageError(pf.problem.source + ": --cost needs a [tune] section");
    return bench_cost(pf.problem, *pf.tune, a.repeats);
  }
  if (a.batch) return bench_batch(pf.problem, scheme, a.repeats);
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
  cmd->add_flag("--batch", a->batch,
                "rollouts/s: scalar vs batch (SIMD lanes, each kernel this CPU runs) vs 2 threads, same run");
  cmd->add_option("--repeats", a->repeats, "timed rollouts (after 5 warm-up runs)")->check(integer_in(1, 10000000));
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
