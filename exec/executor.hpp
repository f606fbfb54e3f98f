#pragma once
// The ordered executor: evaluates f(i) for the indices of a work list on all workers and
// hands the records to one writer, in increasing index order, whatever the backend and the
// number of workers. The result is a function of f and the work list alone (style point 15).
//
// Backends: ThreadExecutor (a std::thread pool, here) and MpiExecutor (mpi_executor.hpp).
// Scheduling is dynamic and chunked: a worker takes the next chunk of consecutive indices
// when it has room; chunk sizes change speed only, never the bytes delivered.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "exec/record.hpp"
#include "src/interrupt.hpp"

namespace ftstune::exec {

/// Half-open index range [begin, end).
struct IndexRange {
  std::uint64_t begin = 0, end = 0;
  std::uint64_t size() const { return end > begin ? end - begin : 0; }
};

/// The sample function: must be a pure function of the index (derive randomness from
/// sample_seed(campaign_seed, index)), callable from several threads at once. It may throw;
/// the run then fails at the lowest index that threw (see ExecStatus::kSampleFailed).
using SampleFn = std::function<Record(std::uint64_t index)>;
/// Optional companion of a SampleFn that evaluates up to `width` consecutive indices at once
/// (e.g. W rollouts in SIMD lanes): run(begin, n, out) fills out[0..n) with the records f gives
/// for begin, begin + 1, ... — exactly those, so it changes speed, never bytes. A group that
/// throws is evaluated again by f index by index, so the failing index is the one f names.
struct GroupFn {
  std::uint64_t width = 0;  // 0 or 1: no groups
  std::function<void(std::uint64_t begin, std::uint64_t n, Record* out)> run;
  bool on() const { return width > 1 && run; }
};
/// The writer: called on the calling thread (rank 0 under MPI), in increasing index order,
/// once per delivered index.
using SinkFn = std::function<void(std::uint64_t index, Record&& record)>;

enum class ExecStatus {
  kCompleted,     ///< every index of the work list was delivered
  kInterrupted,   ///< the stop flag was raised (or a rank was interrupted); a prefix was delivered
  kSampleFailed,  ///< f threw at `failed_index`; every index before it was delivered
  kRankLost,      ///< an MPI rank went silent past the timeout (`lost_rank`); see mpi_executor.hpp
  kBadInput,      ///< the work list or options are invalid (message says which)
};
const char* to_string(ExecStatus s);

struct ExecOptions {
  /// Indices per chunk; 0 picks clamp(n / (64·workers), 1, 64), rounded up to a multiple of
  /// the group width. Changes speed, not bytes.
  std::uint64_t chunk = 0;
  /// Evaluates chunks in groups of group.width indices when on (under MPI each rank uses its
  /// own; ranks may differ in width, e.g. CPUs with other SIMD kernels: the bytes do not).
  GroupFn group;
  /// Non-zero stops the run: samples under way finish, nothing new starts. By default the
  /// core's interrupt flag, which the command line's SIGINT/SIGTERM handler sets
  /// (src/interrupt.hpp); nullptr: never.
  const std::atomic<int>* stop = &interrupt_signal();
  /// Also polled (on the writer thread, every few ms) when set: true stops like `stop`.
  std::function<bool()> should_stop;
  /// Called on the writer thread after records were delivered, with the count so far.
  std::function<void(std::uint64_t delivered)> on_progress;
  /// Called once on the writer thread when a stop or a failure begins, after the records
  /// already in order were delivered and before waiting for work under way (or for other
  /// ranks): the place to save state (the campaign writes its manifest here).
  std::function<void()> on_stop;
};

struct ExecResult {
  ExecStatus status = ExecStatus::kCompleted;
  std::string message;                ///< empty when completed
  std::uint64_t delivered = 0;        ///< records handed to the sink (a prefix of the work list)
  std::uint64_t failed_index = 0;     ///< with kSampleFailed
  int lost_rank = -1;                 ///< with kRankLost
  bool ok() const { return status == ExecStatus::kCompleted; }
};

/// A backend. run() is called by every process of the backend with the same arguments
/// (under MPI: collectively, by all ranks; only rank 0's work list and sink are used).
class Executor {
 public:
  virtual ~Executor() = default;
  /// Evaluates f on every index of `work` (sorted, disjoint ranges) and delivers the records
  /// to `sink` in increasing index order. Never throws for a failing f (see ExecStatus).
  virtual ExecResult run(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                         const ExecOptions& options) = 0;
  /// True on the one process that writes (always for threads; rank 0 under MPI).
  virtual bool is_writer() const { return true; }
  /// Compute threads in all processes.
  virtual int workers() const = 0;
  /// Replaces `bytes` on every process by the writer's (collective; no-op for threads).
  virtual void broadcast(std::string& bytes) { (void)bytes; }
  /// "threads: 2" / "mpi: 3 ranks × 1 thread".
  virtual std::string describe() const = 0;
};

/// T compute threads on this machine; the calling thread reorders and writes.
class ThreadExecutor final : public Executor {
 public:
  /// threads >= 1 (std::logic_error otherwise).
  explicit ThreadExecutor(int threads);
  ~ThreadExecutor() override;
  ExecResult run(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                 const ExecOptions& options) override;
  int workers() const override;
  std::string describe() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Results of map_tasks: records[i] is task i's, on every process.
struct TaskResults {
  ExecResult exec;
  std::vector<Record> records;
};

/// "Evaluate these K independent tasks, give me the results in order" for searches
/// (multi-start optimisation, bisection probes): runs task(0..k−1) on `executor` and returns
/// the records in index order on every process (collective under MPI). The records are
/// identical for any thread or rank count. On failure `records` holds the delivered prefix.
TaskResults map_tasks(Executor& executor, std::uint64_t k, const SampleFn& task, const ExecOptions& options = {});

/// A rank of the MPI job went silent (ExecStatus::kRankLost): the command line ends the job
/// with MPI_Abort after printing the message (MPI_Finalize would wait for the rank forever).
class RankLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// After map_tasks: nothing when `r` completed, else Interrupted (a stop; also when this
/// process's interrupt flag is set), RankLost, or std::runtime_error with the message;
/// `during` says what ran ("the random baseline of falsify").
void raise_if_failed(const ExecResult& r, const char* during);

/// True if `options` asks to stop now.
inline bool stop_requested(const ExecOptions& options) {
  return (options.stop && options.stop->load(std::memory_order_relaxed) != 0) ||
         (options.should_stop && options.should_stop());
}

/// Validates a work list: ranges sorted, disjoint, non-empty. Returns an empty string or
/// the reason.
std::string check_work_list(const std::vector<IndexRange>& work);

}  // namespace ftstune::exec
