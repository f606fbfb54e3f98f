#include "exec/executor.hpp"

#include <stdexcept>

#include "exec/local_pool.hpp"

namespace ftstune::exec {

const char* to_string(ExecStatus s) {
  switch (s) {
    case ExecStatus::kCompleted: return "completed";
    case ExecStatus::kInterrupted: return "interrupted";
    case ExecStatus::kSampleFailed: return "sample failed";
    case ExecStatus::kRankLost: return "rank lost";
    case ExecStatus::kBadInput: return "bad input";
  }
  return "?";
}

std::string check_work_list(const std::vector<IndexRange>& work) {
  for (std::size_t i = 0; i < work.size(); ++i) {
    if (work[i].end <= work[i].begin)
      return "work range " + std::to_string(i) + " [" + std::to_string(work[i].begin) + ", " +
             std::to_string(work[i].end) + ") is empty or reversed";
    if (i > 0 && work[i].begin < work[i - 1].end)
      return "work ranges " + std::to_string(i - 1) + " and " + std::to_string(i) + " overlap or are out of order";
  }
  return {};
}

struct ThreadExecutor::Impl {
  explicit Impl(int threads) : pool(threads) {}
  detail::LocalPool pool;
};

ThreadExecutor::ThreadExecutor(int threads) {
  if (threads < 1) throw std::logic_error("ThreadExecutor: threads must be >= 1, got " + std::to_string(threads));
  impl_ = std::make_unique<Impl>(threads);
}

ThreadExecutor::~ThreadExecutor() = default;

int ThreadExecutor::workers() const { return impl_->pool.threads(); }

std::string ThreadExecutor::describe() const { return "threads: " + std::to_string(workers()); }

ExecResult ThreadExecutor::run(const std::vector<IndexRange>& work, const SampleFn& f, const SinkFn& sink,
                               const ExecOptions& options) {
  if (std::string why = check_work_list(work); !why.empty()) return {ExecStatus::kBadInput, why};
  detail::LocalPool& pool = impl_->pool;
  const int t = pool.threads();
  const std::uint64_t n = detail::total_size(work);
  const std::uint64_t chunk =
      options.chunk ? options.chunk : detail::auto_chunk(n, t, options.group.on() ? options.group.width : 1);
  const std::size_t capacity = 2 * static_cast<std::size_t>(t);
  detail::Scheduler sched(work, chunk, 8 * capacity);
  std::vector<detail::ChunkResult> results;
  bool stopping = false, stop_announced = false;
  pool.start(&f, &options.group);
  for (;;) {
    if (!stopping && stop_requested(options)) {
      stopping = true;
      pool.cancel();
    }
    if (stopping && !stop_announced) {
      stop_announced = true;
      if (options.on_stop) options.on_stop();
    }
    if (!stopping)
      while (pool.in_flight() < capacity && sched.can_assign()) pool.push(sched.assign());
    if (pool.in_flight() == 0 && (stopping || sched.halted() || sched.assignment_over())) break;
    results.clear();
    pool.collect(results, std::chrono::milliseconds(50));
    for (auto& r : results) sched.add(std::move(r));
    if (sched.drain(sink) && options.on_progress) options.on_progress(sched.delivered());
    if (sched.halted() && !stopping) {
      stopping = true;  // a failure (or a stop) reached in order: nothing after it matters
      pool.cancel();
    }
  }
  pool.finish();
  return sched.result(stopping && !sched.halted(), "stop requested");
}

void raise_if_failed(const ExecResult& r, const char* during) {
  if (r.ok()) return;
  throw_if_interrupted(during);
  switch (r.status) {
    case ExecStatus::kInterrupted: throw Interrupted(std::string("interrupted during ") + during);
    case ExecStatus::kRankLost: throw RankLost(r.message);
    default: throw std::runtime_error(std::string(during) + ": " + r.message);
  }
}

TaskResults map_tasks(Executor& executor, std::uint64_t k, const SampleFn& task, const ExecOptions& options) {
  TaskResults out;
  std::vector<IndexRange> work;
  if (k > 0) work.push_back({0, k});
  if (executor.is_writer()) out.records.reserve(static_cast<std::size_t>(k));
  out.exec = executor.run(work, task, [&](std::uint64_t, Record&& r) { out.records.push_back(std::move(r)); }, options);
  if (out.exec.status == ExecStatus::kRankLost) return out;  // no collective after a lost rank
  // Share the records (and the status) with every process.
  std::string bytes;
  if (executor.is_writer()) {
    put_u32(bytes, static_cast<std::uint32_t>(out.exec.status));
    put_u64(bytes, out.exec.failed_index);
    put_u32(bytes, static_cast<std::uint32_t>(out.exec.message.size()));
    bytes += out.exec.message;
    put_u64(bytes, out.records.size());
    for (std::size_t i = 0; i < out.records.size(); ++i) append_record(bytes, i, out.records[i]);
  }
  executor.broadcast(bytes);
  if (!executor.is_writer()) {
    std::size_t pos = 0;
    std::uint32_t status = 0, mlen = 0;
    std::uint64_t n = 0;
    get_u32(bytes, pos, status);
    get_u64(bytes, pos, out.exec.failed_index);
    get_u32(bytes, pos, mlen);
    out.exec.status = static_cast<ExecStatus>(status);
    out.exec.message.assign(bytes, pos, mlen);
    pos += mlen;
    get_u64(bytes, pos, n);
    out.records.resize(static_cast<std::size_t>(n));
    for (std::uint64_t i = 0; i < n; ++i) {
      std::uint64_t index;
      parse_record(bytes, pos, index, out.records[i]);
    }
    out.exec.delivered = n;
  }
  return out;
}

}  // namespace ftstune::exec
