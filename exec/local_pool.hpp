#pragma once
// Internal pieces shared by the thread and MPI backends: chunks, a pool of compute threads
// that evaluates chunks, and the scheduler that hands out chunks in sequence and reorders
// finished chunks into index order for the writer.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "exec/executor.hpp"

namespace ftstune::exec::detail {

/// Consecutive indices [begin, end) of one range of the work list; `seq` numbers chunks in
/// index order, so delivering chunks in seq order delivers indices in order.
struct Chunk {
  std::uint64_t seq = 0, begin = 0, end = 0;
};

enum class ChunkState : std::uint32_t { kDone = 0, kStopped = 1, kThrew = 2 };

/// A finished chunk: records for begin, begin + 1, ... — all of them if kDone, the prefix
/// before the stop or the throw otherwise.
struct ChunkResult {
  std::uint64_t seq = 0, begin = 0;
  ChunkState state = ChunkState::kDone;
  std::uint64_t error_index = 0;
  std::string error;
  std::vector<Record> records;
};

void encode_chunk_result(std::string& out, const ChunkResult& r);
bool decode_chunk_result(const std::string& in, ChunkResult& r);

/// Splits a work list into chunks of at most `chunk` indices, lazily, in order.
class ChunkCursor {
 public:
  ChunkCursor(const std::vector<IndexRange>& work, std::uint64_t chunk);
  bool has_next() const { return range_ < work_->size(); }
  std::uint64_t peek_seq() const { return seq_; }
  Chunk next();

 private:
  const std::vector<IndexRange>* work_;
  std::uint64_t chunk_, seq_ = 0, pos_ = 0;
  std::size_t range_ = 0;
  void skip_empty();
};

/// T compute threads evaluating chunks pushed by one owner thread.
class LocalPool {
 public:
  explicit LocalPool(int threads);
  ~LocalPool();
  LocalPool(const LocalPool&) = delete;
  LocalPool& operator=(const LocalPool&) = delete;
  int threads() const { return static_cast<int>(threads_.size()); }
  /// Starts a run of `f` (which must outlive it, until finish()), in groups when `group` is on.
  void start(const SampleFn* f, const GroupFn* group = nullptr);
  void push(const Chunk& c);
  /// Chunks pushed and not yet collected (nor dropped by cancel()).
  std::size_t in_flight() const { return in_flight_; }
  /// Waits up to `timeout` for finished chunks and appends them to `out`.
  void collect(std::vector<ChunkResult>& out, std::chrono::microseconds timeout);
  /// Wakes the owner blocked in collect() (e.g. to poll MPI).
  void wake();
  /// Samples under way finish; chunks under way return kStopped; queued ones are dropped.
  void cancel();
  /// Ends the run: cancels, waits for running chunks, discards every result.
  void finish();

 private:
  void work();
  std::vector<std::thread> threads_;
  std::mutex m_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<Chunk> queue_;
  std::vector<ChunkResult> done_;
  int running_ = 0;
  bool shutdown_ = false, woken_ = false;
  std::atomic<bool> cancel_{false};
  const SampleFn* f_ = nullptr;
  const GroupFn* group_ = nullptr;
  std::size_t in_flight_ = 0;  // owner thread only
};

/// Hands out chunks in seq order, no further than `window` chunks ahead of the writer and
/// not past the first chunk known to have failed, and delivers finished chunks in order.
class Scheduler {
 public:
  Scheduler(const std::vector<IndexRange>& work, std::uint64_t chunk, std::uint64_t window);
  /// A chunk may be handed out now.
  bool can_assign() const;
  Chunk assign() { return cursor_.next(); }
  /// True when every chunk that will ever be assigned has been (none left, or past a failure).
  bool assignment_over() const;
  void add(ChunkResult&& r);
  /// Delivers the chunks that are next in order; returns the number of records delivered.
  std::uint64_t drain(const SinkFn& sink);
  bool halted() const { return halted_; }
  ChunkState halt_state() const { return halt_state_; }
  std::uint64_t delivered() const { return delivered_; }
  /// Fills status, message and counts of an ExecResult from the final state.
  ExecResult result(bool stopped, const std::string& stop_reason) const;

 private:
  ChunkCursor cursor_;
  std::uint64_t window_;
  std::map<std::uint64_t, ChunkResult> pending_;
  std::uint64_t total_ = 0, next_seq_ = 0, delivered_ = 0, halt_seq_ = UINT64_MAX;
  bool halted_ = false;
  ChunkState halt_state_ = ChunkState::kDone;
  std::uint64_t halt_index_ = 0;
  std::string halt_error_;
};

/// Default chunk size for n indices on w workers: clamp(n / (64 w), 1, 64), rounded up to a
/// multiple of `group` (a group's width) when group > 1.
std::uint64_t auto_chunk(std::uint64_t n, int w, std::uint64_t group = 1);
std::uint64_t total_size(const std::vector<IndexRange>& work);

}  // namespace ftstune::exec::detail
