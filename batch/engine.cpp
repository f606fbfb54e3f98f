// The rollout engine (batch/engine.hpp): runs grouped by family, each group flown in lanes or
// its runs one by one, the jobs striped over the worker threads.

#include "batch/engine.hpp"

#include "src/interrupt.hpp"

#include <algorithm>
#include <stdexcept>

#include "src/thread_pool.hpp"

namespace ftstune::batch {

/// Runs that can share a runner: a representative problem, and whether they fly in lanes.
struct RolloutEngine::Family {
  Problem rep;
  bool lanes = false;
};

/// A worker thread's own runners and workspaces, per family.
struct RolloutEngine::Worker {
  struct Slot {
    std::unique_ptr<BatchRunner> runner;
    std::vector<RolloutWorkspace<double>> lane_ws;  // one per lane: the rows copied out of the lanes
    std::vector<StepRecord<double>*> rows;
    std::vector<RolloutResult> results;
    RolloutWorkspace<double> scalar_ws;
    std::vector<const Problem*> problems;
  };
  std::vector<Slot> slots;  // by family
};

namespace {
/// Families kept between calls (their runners and workspaces); beyond this the cache restarts.
constexpr std::size_t kMaxFamilies = 32;
}  // namespace

RolloutEngine::RolloutEngine(Scheme scheme, const EngineOptions& opt) : scheme_(scheme), opt_(opt) {
  if (opt_.threads < 1) throw std::logic_error("RolloutEngine: threads must be at least 1");
  if (opt_.lanes) {
    const KernelChoice k = lane_kernel(opt_.batch);  // throws for a bad isa / $FTSTUNE_SIMD_ISA
    lanes_ = k.lanes;
    isa_ = k.isa;
  }
  workers_.resize(static_cast<std::size_t>(opt_.threads));
  for (auto& w : workers_) w = std::make_unique<Worker>();
  if (opt_.threads > 1) pool_ = std::make_unique<ThreadPool>(opt_.threads);
}

RolloutEngine::~RolloutEngine() = default;

bool RolloutEngine::flies_in_lanes(const Problem& pb) const { return lanes_pay(pb.steps(), lanes_); }

std::size_t RolloutEngine::family_of(const Problem& p) const {
  for (std::size_t f = 0; f < families_.size(); ++f)
    if (same_lane_family(families_[f]->rep, p)) return f;
  return families_.size();
}

void RolloutEngine::make_jobs(const Problem* const* runs, std::size_t n) {
  if (families_.size() > kMaxFamilies) {  // a long series of other families: start the cache again
    families_.clear();
    by_family_.clear();
    for (auto& w : workers_) w->slots.clear();
  }
  // the runs of each family, in the order the families first appear
  for (auto& f : by_family_) f.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = family_of(*runs[i]);
    if (f == families_.size()) {
      auto fam = std::make_unique<Family>();
      fam->rep = *runs[i];
      fam->lanes = flies_in_lanes(fam->rep);
      families_.push_back(std::move(fam));
    }
    if (by_family_.size() <= f) by_family_.resize(f + 1);
    by_family_[f].push_back(i);
  }
  order_.clear();
  jobs_.clear();
  const auto W = static_cast<std::size_t>(std::max(lanes_, 1));
  for (std::size_t f = 0; f < by_family_.size(); ++f) {
    const std::vector<std::size_t>& r = by_family_[f];
    const std::size_t first = order_.size();
    order_.insert(order_.end(), r.begin(), r.end());
    if (families_[f]->lanes && r.size() >= 2) {
      for (std::size_t a = 0; a < r.size(); a += W) jobs_.push_back({f, true, first + a, std::min(W, r.size() - a)});
    } else {
      for (std::size_t a = 0; a < r.size(); ++a) jobs_.push_back({f, false, first + a, 1});
    }
  }
}

RolloutEngine::Plan RolloutEngine::plan(const Problem* const* runs, std::size_t n) {
  make_jobs(runs, n);
  Plan p;
  for (const Job& j : jobs_) {
    if (j.lanes) ++p.lane_groups;
    else ++p.scalar_runs;
  }
  p.threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(opt_.threads), jobs_.size()));
  return p;
}

void RolloutEngine::fly(const Problem* const* runs, std::size_t n, const Done& done) {
  run_jobs(runs, n, &done, nullptr);
}

void RolloutEngine::fly(const Problem* const* runs, std::size_t n, RolloutResult* results) {
  run_jobs(runs, n, nullptr, results);
}

void RolloutEngine::run_jobs(const Problem* const* runs, std::size_t n, const Done* done, RolloutResult* results) {
  last_ = plan(runs, n);
  const int used = last_.threads;
  // a SIGINT/SIGTERM skips the jobs not started and is raised here, on the caller's thread
  if (used <= 1) {
    for (const Job& j : jobs_)
      if (!interrupted()) run_job(*workers_[0], j, runs, done, results);
  } else {
    // static striping: worker t flies jobs t, t + used, ... (each with its own runners)
    pool_->parallel_for(used, [this, used, runs, done, results](int t) {
      for (std::size_t j = static_cast<std::size_t>(t); j < jobs_.size() && !interrupted(); j += static_cast<std::size_t>(used))
        run_job(*workers_[static_cast<std::size_t>(t)], jobs_[j], runs, done, results);
    });
  }
  throw_if_interrupted("a batch of rollouts");
}

void RolloutEngine::run_job(Worker& w, const Job& job, const Problem* const* runs, const Done* done,
                            RolloutResult* results) {
  if (w.slots.size() <= job.family) w.slots.resize(job.family + 1);
  Worker::Slot& s = w.slots[job.family];
  if (!job.lanes) {
    const std::size_t i = order_[job.first];
    const Problem& p = *runs[i];
    if (!s.scalar_ws.fits(p)) s.scalar_ws.prepare(p);
    ClosedLoopModel<double> model = closed_loop_model(p, scheme_);
    model.record_V_ct = opt_.batch.record_V_ct;
    const RolloutResult r = rollout<double>(model, initial_state<double>(p), s.scalar_ws, opt_.batch.reuse_predictions);
    if (results) results[i] = r;
    if (done) (*done)(i, r, s.scalar_ws);
    return;
  }
  const Problem& rep = families_[job.family]->rep;
  if (!s.runner) {
    s.runner = make_batch_runner(rep, scheme_, opt_.batch);
    s.results.resize(static_cast<std::size_t>(s.runner->lanes()));
  }
  if (done && s.lane_ws.empty()) {  // a workspace per lane for the rows copied out
    const auto W = static_cast<std::size_t>(s.runner->lanes());
    s.lane_ws.resize(W);
    s.rows.resize(W);
    for (std::size_t l = 0; l < W; ++l) {
      s.lane_ws[l].prepare(rep);
      s.rows[l] = s.lane_ws[l].rows.data();
    }
  }
  s.problems.clear();
  for (std::size_t l = 0; l < job.count; ++l) s.problems.push_back(runs[order_[job.first + l]]);
  const int count = static_cast<int>(job.count);
  if (done) s.runner->run_problems_into(s.problems.data(), count, s.results.data(), s.rows.data());
  else s.runner->run_problems(s.problems.data(), count, s.results.data());
  for (std::size_t l = 0; l < job.count; ++l) {
    const std::size_t i = order_[job.first + l];
    if (results) results[i] = s.results[l];
    if (done) (*done)(i, s.results[l], s.lane_ws[l]);
  }
}

}  // namespace ftstune::batch
