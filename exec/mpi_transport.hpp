#pragma once
// The MPI executor's transport (exec/mpi_executor.cpp): message tags, a polling backoff,
// nonblocking sends that own their buffers, receiving a probed message, and the test-only fault
// injection of tests/campaign_test.sh. Internal to the MPI executor.

#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <memory>
#include <string>

namespace ftstune::exec::mpi_detail {

using Clock = std::chrono::steady_clock;

enum Tag : int {
  kTagWork = 1,       // 0 → w: u64 seq, begin, end
  kTagFinish = 2,     // 0 → w: u32 status; the run is over, send BYE when idle
  kTagHeartbeat = 3,  // both ways, empty
  kTagResult = 4,     // w → 0: an encoded ChunkResult
  kTagInterrupt = 5,  // w → 0: this worker's stop flag was raised
  kTagBye = 6,        // w → 0: the worker's last message of this run
};

inline double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

inline std::string fmt_s(double s) {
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
inline std::string receive(MPI_Comm comm, const MPI_Status& st) {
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
inline Fault test_fault() {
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

}  // namespace ftstune::exec::mpi_detail
