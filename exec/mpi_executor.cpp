#include "exec/mpi_executor.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdlib>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <stdexcept>

#include "exec/local_pool.hpp"

namespace ftstune::exec {

namespace {

using Clock = std::chrono::steady_clock;

enum Tag : int {
  kTagWork = 1,       // 0 → w: u64 seq, begin, end
  kTagFinish = 2,     // 0 → w: u32 status; the run is over, send BYE when idle
  kTagHeartbeat = 3,  // both ways, empty
  kTagResult = 4,     // w → 0: an encoded ChunkResult
  kTagInterrupt = 5,  // w → 0: this worker's stop flag was raised
  kTagBye = 6,        // w → 0: the worker's last message of this run
};

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string fmt_s(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}

/// The polling period: 50 µs right after something happened, doubling while nothing does,
/// up to the configured maximum. Busy phases react fast; idle ones cost few wake-ups.
class Backoff {
 public:
  explicit Backoff(int max_us) : max_(std::max(max_us, 1)) {}
  std::chrono::microseconds next() {
    const int now = cur_;
    cur_ = std::min(2 * cur_, max_);
    return std::chrono::microseconds(now);
  }
  void reset() { cur_ = std::min(50, max_); }

 private:
  int max_, cur_ = 50;
};

/// Nonblocking sends whose buffers live until MPI is done with them.
class Outbox {
 public:
  explicit Outbox(MPI_Comm comm) : comm_(comm) {}
  ~Outbox() {
    for (auto& p : q_) MPI_Request_free(&p.req);  // only after a lost rank: the job is aborting
  }
  void send(int dest, int tag, std::string bytes) {
    q_.push_back({MPI_REQUEST_NULL, std::make_unique<std::string>(std::move(bytes))});
    Pending& p = q_.back();
    MPI_Isend(p.buf->data(), static_cast<int>(p.buf->size()), MPI_BYTE, dest, tag, comm_, &p.req);
  }
  void progress() {
    for (auto it = q_.begin(); it != q_.end();) {
      int done = 0;
      MPI_Test(&it->req, &done, MPI_STATUS_IGNORE);
      it = done ? q_.erase(it) : std::next(it);
    }
  }
  bool empty() const { return q_.empty(); }

 private:
  struct Pending {
    MPI_Request req;
    std::unique_ptr<std::string> buf;
  };
  MPI_Comm comm_;
  std::deque<Pending> q_;
};

/// Receives a probed message into a string.
std::string receive(MPI_Comm comm, const MPI_Status& st) {
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  std::string buf(static_cast<std::size_t>(count), '\0');
  MPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, comm, MPI_STATUS_IGNORE);
  return buf;
}

/// Test-only fault injection (tests/campaign_test.sh): FTSTUNE_TEST_RANK_FAULT=R:exit:K makes
/// worker rank R end its process (std::_Exit(1), no MPI_Finalize) right after it sent its
/// K-th result (K >= 1, default 1), R:kill:K makes it SIGKILL itself there (a crash, the OOM
/// killer), R:hang:K makes it stop talking instead (a rank that hangs, which only the rank
/// timeout notices). Unset or malformed: nothing.
struct Fault {
  int rank = -1;
  long after = 1;
  std::string what;
};
Fault test_fault() {
  Fault f;
  const char* v = std::getenv("FTSTUNE_TEST_RANK_FAULT");
  if (!v) return f;
  char* end = nullptr;
  const long r = std::strtol(v, &end, 10);
  if (end == v || *end != ':' || r < 1) return f;
  std::string what(end + 1);
  const std::size_t colon = what.find(':');
  if (colon != std::string::npos) {
    f.after = std::atol(what.c_str() + colon + 1);
    what.resize(colon);
  }
  if ((what != "exit" && what != "kill" && what != "hang") || f.after < 1) return f;
  f.rank = static_cast<int>(r);
  f.what = what;
  return f;
}

}  // namespace

struct MpiExecutor::Impl {
  MPI_Comm comm = MPI_COMM_NULL;
  int rank = 0, size = 1;
  Options opt;
  std::vector<int> threads, pids;
  std::vector<std::string> hosts;
  std::unique_ptr<detail::LocalPool> pool;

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

ExecResult MpiExecutor::Impl::run_master(const std::vector<IndexRange>& work_in, const SampleFn& f, const SinkFn& sink,
                                         const ExecOptions& options) {
  std::string bad = check_work_list(work_in);
  const std::vector<IndexRange> none;
  const std::vector<IndexRange>& work = bad.empty() ? work_in : none;
  int total_threads = 0;
  for (int t : threads) total_threads += t;
  const std::uint64_t chunk = options.chunk ? options.chunk
                                            : detail::auto_chunk(detail::total_size(work), total_threads,
                                                                 options.group.on() ? options.group.width : 1);
  std::vector<std::size_t> cap(static_cast<std::size_t>(size));
  std::size_t cap_sum = 0;
  for (int r = 0; r < size; ++r) cap_sum += cap[r] = static_cast<std::size_t>(threads[r]) + 1;  // one computing, one queued
  detail::Scheduler sched(work, chunk, 8 * cap_sum);
  Outbox out(comm);
  std::vector<std::map<std::uint64_t, detail::Chunk>> held(static_cast<std::size_t>(size));
  std::vector<Clock::time_point> heard(static_cast<std::size_t>(size), Clock::now()), sent = heard;
  std::vector<bool> bye(static_cast<std::size_t>(size), false);
  bye[0] = true;
  bool stopping = false, finish_sent = false, stop_announced = false;
  std::string stop_reason;
  std::vector<detail::ChunkResult> results;
  Backoff poll(opt.poll_us);
  pool->start(&f, &options.group);

  auto begin_stop = [&](std::string why) {
    if (stopping) return;
    stopping = true;
    stop_reason = std::move(why);
    pool->cancel();
  };
  auto remote_held = [&] {
    std::size_t n = 0;
    for (int r = 1; r < size; ++r) n += held[r].size();
    return n;
  };

  for (;;) {
    const auto now = Clock::now();
    if (stop_requested(options)) begin_stop("stop requested on rank 0");

    // Messages from the workers.
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm, &flag, &st);
      if (!flag) break;
      const int w = st.MPI_SOURCE;
      std::string msg = receive(comm, st);
      heard[w] = Clock::now();
      poll.reset();
      if (st.MPI_TAG == kTagResult) {
        detail::ChunkResult r;
        if (!detail::decode_chunk_result(msg, r) || !held[w].erase(r.seq)) {
          begin_stop("protocol error: a malformed or unexpected result from " + name(w));
          continue;
        }
        sched.add(std::move(r));
      } else if (st.MPI_TAG == kTagInterrupt) {
        begin_stop(name(w) + " was interrupted");
      } else if (st.MPI_TAG == kTagBye) {
        bye[w] = true;
      }
    }
    // Local results (this also sleeps up to one polling period).
    results.clear();
    pool->collect(results, poll.next());
    if (!results.empty()) poll.reset();
    for (auto& r : results) sched.add(std::move(r));

    // Hand out chunks: to rank 0's pool or to the remote rank with the most room.
    if (!stopping) {
      while (sched.can_assign()) {
        int target = -1;
        std::size_t room = 0;
        if (pool->in_flight() < cap[0]) {
          target = 0;
          room = cap[0] - pool->in_flight();
        }
        for (int r = 1; r < size; ++r)
          if (held[r].size() < cap[r] && cap[r] - held[r].size() > room) {
            target = r;
            room = cap[r] - held[r].size();
          }
        if (target < 0) break;
        const detail::Chunk c = sched.assign();
        if (target == 0) {
          pool->push(c);
        } else {
          std::string b;
          put_u64(b, c.seq);
          put_u64(b, c.begin);
          put_u64(b, c.end);
          out.send(target, kTagWork, std::move(b));
          held[target].emplace(c.seq, c);
          sent[target] = Clock::now();
        }
      }
    }

    // Deliver in order.
    if (sched.drain(sink) && options.on_progress) options.on_progress(sched.delivered());
    if (sched.halted()) begin_stop("");
    if (stopping && !stop_announced) {
      stop_announced = true;
      if (options.on_stop) options.on_stop();
    }

    // Finished (or stopping): tell the workers, then wait for their BYE.
    const bool idle = pool->in_flight() == 0 && remote_held() == 0;
    if (!finish_sent && (stopping || (sched.assignment_over() && idle))) {
      finish_sent = true;
      std::string b;
      const ExecStatus st = !stopping ? ExecStatus::kCompleted
                            : sched.halted() && sched.halt_state() == detail::ChunkState::kThrew ? ExecStatus::kSampleFailed
                                                                                                  : ExecStatus::kInterrupted;
      put_u32(b, static_cast<std::uint32_t>(st));
      for (int r = 1; r < size; ++r) {
        out.send(r, kTagFinish, b);
        sent[r] = Clock::now();
      }
    }
    if (finish_sent && pool->in_flight() == 0 && std::all_of(bye.begin(), bye.end(), [](bool b) { return b; })) {
      out.progress();
      if (out.empty()) break;
    }

    // Heartbeats, and the watchdog.
    out.progress();
    for (int r = 1; r < size; ++r) {
      if (bye[r]) continue;
      if (seconds(now - sent[r]) >= opt.heartbeat_s) {
        out.send(r, kTagHeartbeat, {});
        sent[r] = now;
      }
      const double silent = seconds(Clock::now() - heard[r]);
      if (opt.rank_timeout_s > 0 && silent > opt.rank_timeout_s) {
        pool->finish();
        ExecResult res = sched.result(true, "");
        res.status = ExecStatus::kRankLost;
        res.lost_rank = r;
        std::string holds;
        if (!held[r].empty())
          holds = " while holding " + std::to_string(held[r].size()) + " chunk(s), samples " +
                  std::to_string(held[r].begin()->second.begin) + ".." + std::to_string(held[r].rbegin()->second.end - 1);
        char s[32];
        std::snprintf(s, sizeof s, "%.1f", silent);
        res.message = name(r) + " has sent nothing for " + s + " s (rank timeout " + fmt_s(opt.rank_timeout_s) +
                      " s)" + holds + ": it died or hangs; " + std::to_string(res.delivered) +
                      " samples were delivered in order; end the job with MPI_Abort";
        return res;
      }
    }
  }
  pool->finish();
  if (!bad.empty()) return {ExecStatus::kBadInput, bad};
  return sched.result(stopping, stop_reason.empty() ? "stopped" : stop_reason);
}

ExecResult MpiExecutor::Impl::run_worker(const SampleFn& f, const ExecOptions& options) {
  Outbox out(comm);
  auto heard = Clock::now(), sent = heard;
  // The watchdog starts with rank 0's first message of the run: before it, rank 0 may
  // still be preparing (verifying a large resumed campaign), and it sends nothing then.
  bool started = false, finished = false, interrupt_sent = false;
  ExecStatus final_status = ExecStatus::kCompleted;
  std::vector<detail::ChunkResult> results;
  Backoff poll(opt.poll_us);
  const Fault fault = test_fault();
  long results_sent = 0;
  pool->start(&f, &options.group);
  for (;;) {
    const auto now = Clock::now();
    if (fault.rank == rank && results_sent >= fault.after) {  // the K-th result went out last time round
      out.progress();
      ::usleep(100000);  // let it reach rank 0
      if (fault.what == "exit") std::_Exit(1);
      if (fault.what == "kill") ::raise(SIGKILL);
      for (;;) ::sleep(1000);
    }
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, MPI_ANY_TAG, comm, &flag, &st);
      if (!flag) break;
      std::string msg = receive(comm, st);
      heard = Clock::now();
      started = true;
      poll.reset();
      if (st.MPI_TAG == kTagWork) {
        std::size_t pos = 0;
        detail::Chunk c;
        get_u64(msg, pos, c.seq);
        get_u64(msg, pos, c.begin);
        get_u64(msg, pos, c.end);
        pool->push(c);  // after cancel() it comes back at once as kStopped with no records
      } else if (st.MPI_TAG == kTagFinish) {
        std::size_t pos = 0;
        std::uint32_t s = 0;
        get_u32(msg, pos, s);
        final_status = static_cast<ExecStatus>(s);
        finished = true;
        pool->cancel();
      }
    }
    if (!interrupt_sent && !finished && stop_requested(options)) {
      interrupt_sent = true;
      out.send(0, kTagInterrupt, {});
      sent = Clock::now();
      pool->cancel();
    }
    results.clear();
    pool->collect(results, poll.next());
    if (!results.empty()) poll.reset();
    if (!finished)
      for (const auto& r : results) {
        std::string b;
        detail::encode_chunk_result(b, r);
        out.send(0, kTagResult, std::move(b));
        sent = Clock::now();
        ++results_sent;
      }
    if (finished && pool->in_flight() == 0) break;
    out.progress();
    if (seconds(now - sent) >= opt.heartbeat_s) {
      out.send(0, kTagHeartbeat, {});
      sent = now;
    }
    const double silent = seconds(Clock::now() - heard);
    if (started && opt.rank_timeout_s > 0 && silent > opt.rank_timeout_s) {
      pool->finish();
      ExecResult res;
      res.status = ExecStatus::kRankLost;
      res.lost_rank = 0;
      char s[32];
      std::snprintf(s, sizeof s, "%.1f", silent);
      res.message = name(0) + " has sent nothing for " + std::string(s) + " s (rank timeout " +
                    fmt_s(opt.rank_timeout_s) + " s), seen from " + name(rank) + "; end the job with MPI_Abort";
      return res;
    }
  }
  pool->finish();
  out.send(0, kTagBye, {});
  const auto t0 = Clock::now();
  while (out.progress(), !out.empty()) {
    if (opt.rank_timeout_s > 0 && seconds(Clock::now() - t0) > opt.rank_timeout_s) {
      ExecResult res;
      res.status = ExecStatus::kRankLost;
      res.lost_rank = 0;
      res.message = name(0) + " did not take " + name(rank) + "'s last messages; end the job with MPI_Abort";
      return res;
    }
    ::usleep(static_cast<useconds_t>(opt.poll_us));
  }
  // A worker reports its own trouble only (its stop flag); how the run ended is rank 0's
  // to say, so that mpirun's exit code is rank 0's.
  ExecResult res;
  res.status = interrupt_sent ? ExecStatus::kInterrupted : ExecStatus::kCompleted;
  if (interrupt_sent) res.message = "stopped by a signal on " + name(rank);
  else if (final_status != ExecStatus::kCompleted) res.message = std::string("rank 0 ended the run: ") + to_string(final_status);
  return res;
}

}  // namespace ftstune::exec
