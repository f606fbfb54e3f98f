#pragma once
// The rollout engine: the one place that decides whether runs fly one by one through rollout()
// or W at a time in SIMD lanes (batch/batch_rollout.hpp), and that owns the lane runners, their
// workspaces and the worker threads. Campaigns, tuning costs, falsify's baseline, the Python
// batch and the benchmark fly through it.
//
// A run is a problem (its initial state, plant, vehicle, gains, disturbances, sensors and
// actuators); each flies bitwise as rollout(closed_loop_model(problem, scheme), its initial
// state) with the options' reuse_predictions and record_V_ct, whichever path it takes. Runs of
// one family (lane_family_mismatch: grid, reference, options, sensing, delay) fly W at a time;
// a family with one run, or whose lane workspace would not pay (lanes_pay), flies scalar.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "batch/batch_rollout.hpp"

namespace ftstune {
class ThreadPool;
}

namespace ftstune::batch {

struct EngineOptions {
  bool lanes = true;   // SIMD lanes where they pay; false: every run through rollout()
  BatchOptions batch;  // the kernel (isa, math), reuse_predictions, record_V_ct (the scalar runs alike)
  int threads = 1;     // worker threads of fly (1: the calling thread only)
};

class RolloutEngine {
 public:
  /// Throws UsageError when lanes are on and opt.batch.isa or $FTSTUNE_SIMD_ISA
  /// names no kernel of this build and CPU (lane_width); with no kernel for this CPU at all
  /// the runs fly scalar.
  RolloutEngine(Scheme scheme, const EngineOptions& opt = {});
  ~RolloutEngine();
  RolloutEngine(const RolloutEngine&) = delete;
  RolloutEngine& operator=(const RolloutEngine&) = delete;

  Scheme scheme() const { return scheme_; }
  /// The lanes of the kernel the engine uses (0: every run flies scalar).
  int lanes() const { return lanes_; }
  /// That kernel's ISA (lanes() > 0).
  Isa isa() const { return isa_; }
  const EngineOptions& options() const { return opt_; }
  /// Whether a family of runs like `pb` (two or more) flies in lanes.
  bool flies_in_lanes(const Problem& pb) const;

  /// What the last fly did: lane groups (W runs or fewer, one family), runs flown alone,
  /// threads that got work.
  struct Plan {
    int lane_groups = 0;
    std::size_t scalar_runs = 0;
    int threads = 0;
  };
  /// The plan fly(runs, n, ...) would follow.
  Plan plan(const Problem* const* runs, std::size_t n);
  const Plan& last() const { return last_; }

  /// done(i, result, rows) for run i: its RolloutResult and a workspace holding its rows
  /// (valid during the call). Called once per run, on the worker thread that flew it.
  using Done = std::function<void(std::size_t, const RolloutResult&, const RolloutWorkspace<double>&)>;
  /// Flies runs[0..n) and reports each through `done`. An exception from `done` or a rollout
  /// reaches the caller (the first one; the rest of that worker's runs are skipped). A
  /// SIGINT/SIGTERM (src/interrupt.hpp) skips the runs not started and throws Interrupted.
  void fly(const Problem* const* runs, std::size_t n, const Done& done);
  /// The same without the rows: results[i] only (the lanes' rows are not copied out). Once the
  /// engine has flown runs like these, a call allocates nothing but the lanes' failure texts.
  void fly(const Problem* const* runs, std::size_t n, RolloutResult* results);

 private:
  struct Family;
  struct Worker;
  struct Job {
    std::size_t family;
    bool lanes;         // in lanes, or one run through rollout()
    std::size_t first;  // its runs: order_[first, first + count), up to W (lanes) or one
    std::size_t count;
  };
  /// Groups runs[0..n) into jobs_ (over order_), adding families as they appear.
  void make_jobs(const Problem* const* runs, std::size_t n);
  std::size_t family_of(const Problem& p) const;
  void run_jobs(const Problem* const* runs, std::size_t n, const Done* done, RolloutResult* results);
  void run_job(Worker& w, const Job& job, const Problem* const* runs, const Done* done, RolloutResult* results);

  Scheme scheme_;
  EngineOptions opt_;
  int lanes_ = 0;
  Isa isa_ = Isa::sse2;
  std::vector<std::unique_ptr<Family>> families_;  // representatives, grown by make_jobs
  std::vector<std::vector<std::size_t>> by_family_;  // make_jobs' buffers (kept: no allocation per call)
  std::vector<std::size_t> order_;
  std::vector<Job> jobs_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::unique_ptr<ThreadPool> pool_;
  Plan last_;
};

}  // namespace ftstune::batch
