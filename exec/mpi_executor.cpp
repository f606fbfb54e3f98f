#include "exec/mpi_executor.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdlib>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <stdexcept>

#include "exec/local_pool.hpp"
#include "exec/mpi_transport.hpp"

namespace ftstune::exec {

using namespace mpi_detail;

struct MpiExecutor::Impl {
  MPI_Comm comm = MPI_COMM_NULL;
  int rank = 0, size = 1;
  Options opt;
  std::vector<int> threads, pids;
  std::vector<std::string> hosts;
  std::unique_ptr<detail::LocalPool> pool;

  class Master;
  class Worker;
  ExecResult run_master(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                        const ExecOptions& options);
  ExecResult run_worker(const SampleFn& f, const ExecOptions& options);
  std::string name(int r) const {
    return "rank " + std::to_string(r) + " (pid " + std::to_string(pids[r]) + " on " + hosts[r] + ")";
  }
};

MpiExecutor::MpiExecutor(MPI_Comm comm, const Options& options) : impl_(std::make_unique<Impl>()) {
  int provided = 0, is_main = 0;
  MPI_Query_thread(&provided);
  if (provided < MPI_THREAD_FUNNELED)
    throw std::logic_error("MpiExecutor: initialise MPI with MPI_Init_thread(..., MPI_THREAD_FUNNELED, ...) or better");
  MPI_Is_thread_main(&is_main);
  if (!is_main) throw std::logic_error("MpiExecutor: must be used from the thread that initialised MPI");
  if (options.threads_per_rank < 1) throw std::logic_error("MpiExecutor: threads_per_rank must be >= 1");
  if (!(options.heartbeat_s > 0)) throw std::logic_error("MpiExecutor: heartbeat_s must be > 0");
  if (options.poll_us < 1) throw std::logic_error("MpiExecutor: poll_us must be >= 1");
  Impl& m = *impl_;
  m.opt = options;
  MPI_Comm_dup(comm, &m.comm);
  MPI_Comm_rank(m.comm, &m.rank);
  MPI_Comm_size(m.comm, &m.size);
  // Who is who, for error messages and for capacities: pid, threads, host of every rank.
  int mine[2] = {static_cast<int>(::getpid()), options.threads_per_rank};
  std::vector<int> all(2 * static_cast<std::size_t>(m.size));
  MPI_Allgather(mine, 2, MPI_INT, all.data(), 2, MPI_INT, m.comm);
  char host[MPI_MAX_PROCESSOR_NAME] = {0};
  int len = 0;
  MPI_Get_processor_name(host, &len);
  std::vector<char> hosts(static_cast<std::size_t>(m.size) * MPI_MAX_PROCESSOR_NAME);
  MPI_Allgather(host, MPI_MAX_PROCESSOR_NAME, MPI_CHAR, hosts.data(), MPI_MAX_PROCESSOR_NAME, MPI_CHAR, m.comm);
  for (int r = 0; r < m.size; ++r) {
    m.pids.push_back(all[2 * r]);
    m.threads.push_back(all[2 * r + 1]);
    const char* h = hosts.data() + static_cast<std::size_t>(r) * MPI_MAX_PROCESSOR_NAME;
    m.hosts.emplace_back(h, strnlen(h, MPI_MAX_PROCESSOR_NAME));
  }
  m.pool = std::make_unique<detail::LocalPool>(options.threads_per_rank);
}

MpiExecutor::~MpiExecutor() {
  impl_->pool.reset();
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized && impl_->comm != MPI_COMM_NULL) MPI_Comm_free(&impl_->comm);
}

bool MpiExecutor::is_writer() const { return impl_->rank == 0; }
int MpiExecutor::rank() const { return impl_->rank; }
int MpiExecutor::size() const { return impl_->size; }
std::string MpiExecutor::rank_name(int r) const { return impl_->name(r); }

int MpiExecutor::workers() const {
  int n = 0;
  for (int t : impl_->threads) n += t;
  return n;
}

std::string MpiExecutor::describe() const {
  return "mpi: " + std::to_string(impl_->size) + " rank(s) x " + std::to_string(impl_->opt.threads_per_rank) + " thread(s)";
}

void MpiExecutor::broadcast(std::string& bytes) {
  unsigned long long n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, impl_->comm);
  bytes.resize(static_cast<std::size_t>(n));
  MPI_Bcast(bytes.data(), static_cast<int>(n), MPI_BYTE, 0, impl_->comm);
}

ExecResult MpiExecutor::run(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                            const ExecOptions& options) {
  return impl_->rank == 0 ? impl_->run_master(work, f, sink, options) : impl_->run_worker(f, options);
}

/// Rank 0 during one run: schedules chunks over its own pool and the workers, delivers the
/// records in order, and watches every worker (heartbeats, the rank timeout). One pass of
/// step() per polling period.
class MpiExecutor::Impl::Master {
 public:
  Master(Impl& m, const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink, const ExecOptions& options)
      : m_(m),
        sink_(sink),
        options_(options),
        bad_(check_work_list(work)),
        work_(bad_.empty() ? work : std::vector<IndexRange>{}),
        cap_(static_cast<std::size_t>(m.size)),
        sched_(work_, chunk_size(m, work_, options), capacity(m, cap_)),
        out_(m.comm),
        held_(static_cast<std::size_t>(m.size)),
        heard_(static_cast<std::size_t>(m.size), Clock::now()),
        sent_(heard_),
        bye_(static_cast<std::size_t>(m.size), false),
        poll_(m.opt.poll_us) {
    bye_[0] = true;
    m.pool->start(&f, &options.group);
  }

  ExecResult run() {
    for (;;) {
      const auto now = Clock::now();
      if (stop_requested(options_)) begin_stop("stop requested on rank 0");
      receive_messages();
      collect_local();
      if (!stopping_) assign_chunks();
      deliver();
      if (finish()) break;
      if (std::optional<ExecResult> lost = heartbeats_and_watchdog(now)) return *lost;
    }
    m_.pool->finish();
    if (!bad_.empty()) return {ExecStatus::kBadInput, bad_};
    return sched_.result(stopping_, stop_reason_.empty() ? "stopped" : stop_reason_);
  }

 private:
  static std::uint64_t chunk_size(const Impl& m, const std::vector<IndexRange>& work, const ExecOptions& options) {
    if (options.chunk) return options.chunk;
    int total_threads = 0;
    for (int t : m.threads) total_threads += t;
    return detail::auto_chunk(detail::total_size(work), total_threads, options.group.on() ? options.group.width : 1);
  }
  /// Each rank's room (one chunk computing, one queued per thread); the scheduler's window.
  static std::size_t capacity(const Impl& m, std::vector<std::size_t>& cap) {
    std::size_t sum = 0;
    for (int r = 0; r < m.size; ++r) sum += cap[r] = static_cast<std::size_t>(m.threads[r]) + 1;
    return 8 * sum;
  }

  void begin_stop(std::string why) {
    if (stopping_) return;
    stopping_ = true;
    stop_reason_ = std::move(why);
    m_.pool->cancel();
  }
  std::size_t remote_held() const {
    std::size_t n = 0;
    for (int r = 1; r < m_.size; ++r) n += held_[r].size();
    return n;
  }

  /// The workers' messages: results, interrupts, BYEs.
  void receive_messages() {
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, m_.comm, &flag, &st);
      if (!flag) return;
      const int w = st.MPI_SOURCE;
      std::string msg = receive(m_.comm, st);
      heard_[w] = Clock::now();
      poll_.reset();
      if (st.MPI_TAG == kTagResult) {
        detail::ChunkResult r;
        if (!detail::decode_chunk_result(msg, r) || !held_[w].erase(r.seq)) {
          begin_stop("protocol error: a malformed or unexpected result from " + m_.name(w));
          continue;
        }
        sched_.add(std::move(r));
      } else if (st.MPI_TAG == kTagInterrupt) {
        begin_stop(m_.name(w) + " was interrupted");
      } else if (st.MPI_TAG == kTagBye) {
        bye_[w] = true;
      }
    }
  }

  /// Rank 0's own results (this also sleeps up to one polling period).
  void collect_local() {
    results_.clear();
    m_.pool->collect(results_, poll_.next());
    if (!results_.empty()) poll_.reset();
    for (auto& r : results_) sched_.add(std::move(r));
  }

  /// Hands out chunks: to rank 0's pool or to the remote rank with the most room.
  void assign_chunks() {
    while (sched_.can_assign()) {
      int target = -1;
      std::size_t room = 0;
      if (m_.pool->in_flight() < cap_[0]) {
        target = 0;
        room = cap_[0] - m_.pool->in_flight();
      }
      for (int r = 1; r < m_.size; ++r)
        if (held_[r].size() < cap_[r] && cap_[r] - held_[r].size() > room) {
          target = r;
          room = cap_[r] - held_[r].size();
        }
      if (target < 0) return;
      const detail::Chunk c = sched_.assign();
      if (target == 0) {
        m_.pool->push(c);
      } else {
        std::string b;
        put_u64(b, c.seq);
        put_u64(b, c.begin);
        put_u64(b, c.end);
        out_.send(target, kTagWork, std::move(b));
        held_[target].emplace(c.seq, c);
        sent_[target] = Clock::now();
      }
    }
  }

  /// Delivers what is complete, in order; a halted schedule stops the run.
  void deliver() {
    if (sched_.drain(sink_) && options_.on_progress) options_.on_progress(sched_.delivered());
    if (sched_.halted()) begin_stop("");
    if (stopping_ && !stop_announced_) {
      stop_announced_ = true;
      if (options_.on_stop) options_.on_stop();
    }
  }

  /// Finished (or stopping): tells the workers, then waits for their BYE. True once every
  /// message is out and every worker said BYE.
  bool finish() {
    const bool idle = m_.pool->in_flight() == 0 && remote_held() == 0;
    if (!finish_sent_ && (stopping_ || (sched_.assignment_over() && idle))) {
      finish_sent_ = true;
      std::string b;
      const ExecStatus st = !stopping_ ? ExecStatus::kCompleted
                            : sched_.halted() && sched_.halt_state() == detail::ChunkState::kThrew ? ExecStatus::kSampleFailed
                                                                                                    : ExecStatus::kInterrupted;
      put_u32(b, static_cast<std::uint32_t>(st));
      for (int r = 1; r < m_.size; ++r) {
        out_.send(r, kTagFinish, b);
        sent_[r] = Clock::now();
      }
    }
    if (finish_sent_ && m_.pool->in_flight() == 0 && std::all_of(bye_.begin(), bye_.end(), [](bool b) { return b; })) {
      out_.progress();
      if (out_.empty()) return true;
    }
    return false;
  }

  /// Heartbeats to the workers, and the watchdog: a worker silent past the rank timeout ends
  /// the run (kRankLost, naming it and what it held).
  std::optional<ExecResult> heartbeats_and_watchdog(Clock::time_point now) {
    out_.progress();
    for (int r = 1; r < m_.size; ++r) {
      if (bye_[r]) continue;
      if (seconds(now - sent_[r]) >= m_.opt.heartbeat_s) {
        out_.send(r, kTagHeartbeat, {});
        sent_[r] = now;
      }
      const double silent = seconds(Clock::now() - heard_[r]);
      if (m_.opt.rank_timeout_s > 0 && silent > m_.opt.rank_timeout_s) {
        m_.pool->finish();
        ExecResult res = sched_.result(true, "");
        res.status = ExecStatus::kRankLost;
        res.lost_rank = r;
        std::string holds;
        if (!held_[r].empty())
          holds = " while holding " + std::to_string(held_[r].size()) + " chunk(s), samples " +
                  std::to_string(held_[r].begin()->second.begin) + ".." + std::to_string(held_[r].rbegin()->second.end - 1);
        char s[32];
        std::snprintf(s, sizeof s, "%.1f", silent);
        res.message = m_.name(r) + " has sent nothing for " + s + " s (rank timeout " + fmt_s(m_.opt.rank_timeout_s) +
                      " s)" + holds + ": it died or hangs; " + std::to_string(res.delivered) +
                      " samples were delivered in order; end the job with MPI_Abort";
        return res;
      }
    }
    return std::nullopt;
  }

  Impl& m_;
  const SinkFn& sink_;
  const ExecOptions& options_;
  const std::string bad_;
  const std::vector<IndexRange> work_;
  std::vector<std::size_t> cap_;
  detail::Scheduler sched_;
  Outbox out_;
  std::vector<std::map<std::uint64_t, detail::Chunk>> held_;
  std::vector<Clock::time_point> heard_, sent_;
  std::vector<bool> bye_;
  bool stopping_ = false, finish_sent_ = false, stop_announced_ = false;
  std::string stop_reason_;
  std::vector<detail::ChunkResult> results_;
  Backoff poll_;
};

ExecResult MpiExecutor::Impl::run_master(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                                         const ExecOptions& options) {
  return Master(*this, work, f, sink, options).run();
}

/// A worker rank during one run: takes chunks from rank 0, sends their results back, and
/// watches rank 0 (the rank timeout starts with its first message of the run: before it,
/// rank 0 may still be preparing, e.g. verifying a large resumed campaign).
class MpiExecutor::Impl::Worker {
 public:
  Worker(Impl& m, const SampleFn& f, const ExecOptions& options)
      : m_(m), options_(options), out_(m.comm), heard_(Clock::now()), sent_(heard_), poll_(m.opt.poll_us),
        fault_(test_fault()) {
    m.pool->start(&f, &options.group);
  }

  ExecResult run() {
    for (;;) {
      const auto now = Clock::now();
      inject_fault();
      receive_messages();
      if (!interrupt_sent_ && !finished_ && stop_requested(options_)) {
        interrupt_sent_ = true;
        out_.send(0, kTagInterrupt, {});
        sent_ = Clock::now();
        m_.pool->cancel();
      }
      send_results();
      if (finished_ && m_.pool->in_flight() == 0) break;
      out_.progress();
      if (seconds(now - sent_) >= m_.opt.heartbeat_s) {
        out_.send(0, kTagHeartbeat, {});
        sent_ = now;
      }
      const double silent = seconds(Clock::now() - heard_);
      if (started_ && m_.opt.rank_timeout_s > 0 && silent > m_.opt.rank_timeout_s) {
        m_.pool->finish();
        char s[32];
        std::snprintf(s, sizeof s, "%.1f", silent);
        return lost(m_.name(0) + " has sent nothing for " + std::string(s) + " s (rank timeout " +
                    fmt_s(m_.opt.rank_timeout_s) + " s), seen from " + m_.name(m_.rank) + "; end the job with MPI_Abort");
      }
    }
    m_.pool->finish();
    return say_bye();
  }

 private:
  static ExecResult lost(std::string message) {
    ExecResult res;
    res.status = ExecStatus::kRankLost;
    res.lost_rank = 0;
    res.message = std::move(message);
    return res;
  }

  /// The test-only faults (FTSTUNE_TEST_RANK_FAULT), once the K-th result went out.
  void inject_fault() {
    if (fault_.rank != m_.rank || results_sent_ < fault_.after) return;
    out_.progress();
    ::usleep(100000);  // let it reach rank 0
    if (fault_.what == "exit") std::_Exit(1);
    if (fault_.what == "kill") ::raise(SIGKILL);
    for (;;) ::sleep(1000);
  }

  /// Rank 0's messages: work, the end of the run.
  void receive_messages() {
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, MPI_ANY_TAG, m_.comm, &flag, &st);
      if (!flag) return;
      std::string msg = receive(m_.comm, st);
      heard_ = Clock::now();
      started_ = true;
      poll_.reset();
      if (st.MPI_TAG == kTagWork) {
        std::size_t pos = 0;
        detail::Chunk c;
        get_u64(msg, pos, c.seq);
        get_u64(msg, pos, c.begin);
        get_u64(msg, pos, c.end);
        m_.pool->push(c);  // after cancel() it comes back at once as kStopped with no records
      } else if (st.MPI_TAG == kTagFinish) {
        std::size_t pos = 0;
        std::uint32_t s = 0;
        get_u32(msg, pos, s);
        final_status_ = static_cast<ExecStatus>(s);
        finished_ = true;
        m_.pool->cancel();
      }
    }
  }

  /// The pool's results to rank 0 (none once the run is finished).
  void send_results() {
    results_.clear();
    m_.pool->collect(results_, poll_.next());
    if (!results_.empty()) poll_.reset();
    if (finished_) return;
    for (const auto& r : results_) {
      std::string b;
      detail::encode_chunk_result(b, r);
      out_.send(0, kTagResult, std::move(b));
      sent_ = Clock::now();
      ++results_sent_;
    }
  }

  /// BYE, then the last messages out. A worker reports its own trouble only (its stop flag);
  /// how the run ended is rank 0's to say, so that mpirun's exit code is rank 0's.
  ExecResult say_bye() {
    out_.send(0, kTagBye, {});
    const auto t0 = Clock::now();
    while (out_.progress(), !out_.empty()) {
      if (m_.opt.rank_timeout_s > 0 && seconds(Clock::now() - t0) > m_.opt.rank_timeout_s)
        return lost(m_.name(0) + " did not take " + m_.name(m_.rank) + "'s last messages; end the job with MPI_Abort");
      ::usleep(static_cast<useconds_t>(m_.opt.poll_us));
    }
    ExecResult res;
    res.status = interrupt_sent_ ? ExecStatus::kInterrupted : ExecStatus::kCompleted;
    if (interrupt_sent_) res.message = "stopped by a signal on " + m_.name(m_.rank);
    else if (final_status_ != ExecStatus::kCompleted)
      res.message = std::string("rank 0 ended the run: ") + to_string(final_status_);
    return res;
  }

  Impl& m_;
  const ExecOptions& options_;
  Outbox out_;
  Clock::time_point heard_, sent_;
  bool started_ = false, finished_ = false, interrupt_sent_ = false;
  ExecStatus final_status_ = ExecStatus::kCompleted;
  std::vector<detail::ChunkResult> results_;
  Backoff poll_;
  const Fault fault_;
  long results_sent_ = 0;
};

ExecResult MpiExecutor::Impl::run_worker(const SampleFn& f, const ExecOptions& options) {
  return Worker(*this, f, options).run();
}

}  // namespace ftstune::exec
