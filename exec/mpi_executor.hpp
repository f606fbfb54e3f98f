#pragma once
// The MPI backend of the ordered executor: rank 0 hands out chunks dynamically, evaluates
// chunks itself on its own compute threads, reorders the records and calls the sink; the
// other ranks evaluate the chunks they are sent and return the records.
//
// Threads: every rank has a communication thread (the one that called MPI_Init_thread,
// which makes every MPI call: MPI_THREAD_FUNNELED suffices) and `threads_per_rank` compute
// threads. The communication thread never blocks in MPI: it polls (MPI_Iprobe, MPI_Test,
// nonblocking sends), sleeping in between for 50 µs after any event, doubling while nothing
// happens up to `poll_us` (2 ms): it costs little CPU (measured: 100 µs fixed polling cost
// ~20 % of a 1-rank run, 2 ms none), reacts fast while messages flow, keeps sending
// heartbeats while a long sample runs, and can notice a silent peer. Each rank holds at most
// threads + 1 chunks (one computing, one queued), which hides the polling latency.
//
// Lost ranks:
//  * A rank that dies (SIGKILL, crash, OOM): Open MPI's runtime (mpirun/ORTE) notices the
//    process exit and aborts the whole job itself — it prints "mpirun noticed that process
//    rank R with PID P on node H exited on signal 9 (Killed)", sends SIGTERM then SIGKILL to
//    the other ranks and exits non-zero. Rank 0 gets SIGTERM first: if the caller installed
//    install_stop_signals(), the run stops as interrupted and the manifest is written; in
//    any case the manifest on disk is consistent (written atomically) and --resume continues.
//  * A rank that hangs or stops without exiting (SIGSTOP, a network partition, a deadlock):
//    the runtime does not notice. Each side sends a heartbeat every `heartbeat_s`; a peer
//    silent for `rank_timeout_s` is lost: run() returns ExecStatus::kRankLost naming the rank,
//    its pid and host. MPI_Finalize would then wait for the lost rank forever, so the caller
//    must end the job with MPI_Abort (the campaign command line does, after writing the
//    manifest). A worker that loses rank 0 returns kRankLost too.
//  A sample that takes longer than the timeout is not a lost rank: heartbeats come from
//  the communication thread, not from the sample function. The ranks must enter run()
//  within rank_timeout_s of rank 0 (rank 0 starts its watchdog on entry); a worker starts
//  its own at rank 0's first message of the run, so rank 0 may prepare for as long as it
//  needs before calling run() (a hang of rank 0 before that is not detected).

#include <mpi.h>

#include <memory>
#include <string>
#include <vector>

#include "exec/executor.hpp"

namespace ftstune::exec {

class MpiExecutor final : public Executor {
 public:
  struct Options {
    int threads_per_rank = 1;     ///< compute threads on every rank (rank 0 included), >= 1
    double heartbeat_s = 0.5;     ///< a side silent this long sends a heartbeat
    double rank_timeout_s = 30;   ///< a peer silent this long is lost; <= 0 disables the check
    int poll_us = 2000;           ///< longest polling period (it starts at 50 µs after any event)
  };

  /// Collective over `comm` (duplicated, so our messages never mix with the caller's).
  /// Throws std::logic_error if MPI provides less than MPI_THREAD_FUNNELED or this is not
  /// the main thread; std::logic_error for bad options.
  MpiExecutor(MPI_Comm comm, const Options& options);
  ~MpiExecutor() override;
  MpiExecutor(const MpiExecutor&) = delete;
  MpiExecutor& operator=(const MpiExecutor&) = delete;

  /// Collective: every rank calls it; rank 0's `work` and `sink` are used, the others'
  /// ignored. Workers return when rank 0 ends the run.
  ExecResult run(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                 const ExecOptions& options) override;
  bool is_writer() const override;
  int workers() const override;
  void broadcast(std::string& bytes) override;
  std::string describe() const override;
  int rank() const;
  int size() const;
  /// "rank 2 (pid 4242 on node01)".
  std::string rank_name(int r) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ftstune::exec
