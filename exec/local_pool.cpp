#include "exec/local_pool.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>

#include "src/interrupt.hpp"

namespace ftstune::exec::detail {

void encode_chunk_result(std::string& out, const ChunkResult& r) {
  put_u64(out, r.seq);
  put_u64(out, r.begin);
  put_u32(out, static_cast<std::uint32_t>(r.state));
  put_u64(out, r.error_index);
  put_u32(out, static_cast<std::uint32_t>(r.error.size()));
  out.append(r.error);
  put_u64(out, r.records.size());
  for (std::size_t j = 0; j < r.records.size(); ++j) append_record(out, r.begin + j, r.records[j]);
}

bool decode_chunk_result(const std::string& in, ChunkResult& r) {
  std::size_t pos = 0;
  std::uint32_t state = 0, elen = 0;
  std::uint64_t n = 0;
  if (!get_u64(in, pos, r.seq) || !get_u64(in, pos, r.begin) || !get_u32(in, pos, state) || state > 2 ||
      !get_u64(in, pos, r.error_index) || !get_u32(in, pos, elen) || in.size() - pos < elen)
    return false;
  r.state = static_cast<ChunkState>(state);
  r.error.assign(in, pos, elen);
  pos += elen;
  if (!get_u64(in, pos, n)) return false;
  r.records.clear();
  r.records.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(n, 1u << 20)));
  for (std::uint64_t j = 0; j < n; ++j) {
    std::uint64_t index = 0;
    Record rec;
    if (!parse_record(in, pos, index, rec) || index != r.begin + j) return false;
    r.records.push_back(std::move(rec));
  }
  return pos == in.size();
}

ChunkCursor::ChunkCursor(const std::vector<IndexRange>& work, std::uint64_t chunk)
    : work_(&work), chunk_(std::max<std::uint64_t>(chunk, 1)) {
  skip_empty();
}

void ChunkCursor::skip_empty() {
  while (range_ < work_->size() && pos_ >= (*work_)[range_].size()) {
    ++range_;
    pos_ = 0;
  }
}

Chunk ChunkCursor::next() {
  const IndexRange& r = (*work_)[range_];
  Chunk c;
  c.seq = seq_++;
  c.begin = r.begin + pos_;
  c.end = std::min(r.end, c.begin + chunk_);
  pos_ += c.end - c.begin;
  skip_empty();
  return c;
}

LocalPool::LocalPool(int threads) {
  if (threads < 1) throw std::logic_error("LocalPool: threads must be >= 1");
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { work(); });
}

LocalPool::~LocalPool() {
  {
    std::lock_guard<std::mutex> lock(m_);
    shutdown_ = true;
  }
  cancel_ = true;
  work_cv_.notify_all();
  for (auto& t : threads_) t.join();
}

void LocalPool::start(const SampleFn* f, const GroupFn* group) {
  std::lock_guard<std::mutex> lock(m_);
  f_ = f;
  group_ = group && group->on() ? group : nullptr;
  cancel_ = false;
  in_flight_ = 0;
}

void LocalPool::push(const Chunk& c) {
  {
    std::lock_guard<std::mutex> lock(m_);
    queue_.push_back(c);
  }
  ++in_flight_;
  work_cv_.notify_one();
}

void LocalPool::work() {
  for (;;) {
    Chunk c;
    const SampleFn* f;
    const GroupFn* group;
    {
      std::unique_lock<std::mutex> lock(m_);
      work_cv_.wait(lock, [&] { return shutdown_ || !queue_.empty(); });
      if (shutdown_) return;
      c = queue_.front();
      queue_.pop_front();
      f = f_;
      group = group_;
      ++running_;
    }
    ChunkResult r;
    r.seq = c.seq;
    r.begin = c.begin;
    r.records.reserve(static_cast<std::size_t>(c.end - c.begin));
    auto one = [&](std::uint64_t i) {  // false: f threw at i (recorded in r)
      try {
        r.records.push_back((*f)(i));
        return true;
      } catch (const Interrupted&) {  // a SIGINT/SIGTERM seen inside the sample: stopped, not failed
        r.state = ChunkState::kStopped;
        return false;
      } catch (const std::exception& e) {
        r.error = e.what();
      } catch (...) {
        r.error = "unknown exception";
      }
      r.state = ChunkState::kThrew;
      r.error_index = i;
      return false;
    };
    std::vector<Record> grouped;
    for (std::uint64_t i = c.begin; i < c.end;) {
      if (cancel_.load(std::memory_order_relaxed)) {
        r.state = ChunkState::kStopped;
        break;
      }
      const std::uint64_t n = group ? std::min(group->width, c.end - i) : 1;
      if (n > 1) {
        bool threw = false;
        try {
          grouped.assign(static_cast<std::size_t>(n), Record{});
          group->run(i, n, grouped.data());
        } catch (const Interrupted&) {
          r.state = ChunkState::kStopped;
          break;
        } catch (...) {
          threw = true;  // again index by index below: the failing index is f's
        }
        if (!threw) {
          for (Record& rec : grouped) r.records.push_back(std::move(rec));
          i += n;
          continue;
        }
        bool ok = true;
        for (std::uint64_t j = i; j < i + n && ok; ++j) ok = one(j);
        if (!ok) break;
        i += n;
        continue;
      }
      if (!one(i)) break;
      ++i;
    }
    {
      std::lock_guard<std::mutex> lock(m_);
      --running_;
      done_.push_back(std::move(r));
    }
    done_cv_.notify_all();
  }
}

void LocalPool::collect(std::vector<ChunkResult>& out, std::chrono::microseconds timeout) {
  std::unique_lock<std::mutex> lock(m_);
  if (done_.empty() && !woken_) done_cv_.wait_for(lock, timeout, [&] { return !done_.empty() || woken_; });
  woken_ = false;
  in_flight_ -= done_.size();
  for (auto& r : done_) out.push_back(std::move(r));
  done_.clear();
}

void LocalPool::wake() {
  {
    std::lock_guard<std::mutex> lock(m_);
    woken_ = true;
  }
  done_cv_.notify_all();
}

void LocalPool::cancel() {
  cancel_ = true;
  std::lock_guard<std::mutex> lock(m_);
  in_flight_ -= queue_.size();
  queue_.clear();
}

void LocalPool::finish() {
  cancel();
  std::unique_lock<std::mutex> lock(m_);
  done_cv_.wait(lock, [&] { return running_ == 0; });
  done_.clear();
  in_flight_ = 0;
  f_ = nullptr;
}

Scheduler::Scheduler(const std::vector<IndexRange>& work, std::uint64_t chunk, std::uint64_t window)
    : cursor_(work, chunk), window_(std::max<std::uint64_t>(window, 1)), total_(total_size(work)) {}

bool Scheduler::can_assign() const {
  return !halted_ && cursor_.has_next() && cursor_.peek_seq() < halt_seq_ && cursor_.peek_seq() < next_seq_ + window_;
}

bool Scheduler::assignment_over() const { return halted_ || !cursor_.has_next() || cursor_.peek_seq() >= halt_seq_; }

void Scheduler::add(ChunkResult&& r) {
  if (r.state != ChunkState::kDone) halt_seq_ = std::min(halt_seq_, r.seq + 1);
  const std::uint64_t seq = r.seq;
  pending_.emplace(seq, std::move(r));
}

std::uint64_t Scheduler::drain(const SinkFn& sink) {
  std::uint64_t n = 0;
  while (!halted_) {
    auto it = pending_.find(next_seq_);
    if (it == pending_.end()) break;
    ChunkResult& r = it->second;
    for (std::size_t j = 0; j < r.records.size(); ++j) sink(r.begin + j, std::move(r.records[j]));
    n += r.records.size();
    if (r.state != ChunkState::kDone) {
      halted_ = true;
      halt_state_ = r.state;
      halt_index_ = r.state == ChunkState::kThrew ? r.error_index : r.begin + r.records.size();
      halt_error_ = r.error;
    }
    pending_.erase(it);
    ++next_seq_;
  }
  delivered_ += n;
  return n;
}

ExecResult Scheduler::result(bool stopped, const std::string& stop_reason) const {
  ExecResult res;
  res.delivered = delivered_;
  if (halted_ && halt_state_ == ChunkState::kThrew) {
    res.status = ExecStatus::kSampleFailed;
    res.failed_index = halt_index_;
    res.message = "sample " + std::to_string(halt_index_) + " threw: " + halt_error_;
  } else if (delivered_ < total_) {
    (void)stopped;
    res.status = ExecStatus::kInterrupted;
    res.message = (stop_reason.empty() ? std::string("interrupted") : stop_reason) + " after " +
                  std::to_string(delivered_) + " samples delivered in order";
  }
  return res;
}

std::uint64_t auto_chunk(std::uint64_t n, int w, std::uint64_t group) {
  const std::uint64_t c = std::clamp<std::uint64_t>(n / (64 * static_cast<std::uint64_t>(std::max(w, 1))), 1, 64);
  return group > 1 ? (c + group - 1) / group * group : c;
}

std::uint64_t total_size(const std::vector<IndexRange>& work) {
  std::uint64_t n = 0;
  for (const auto& r : work) n += r.size();
  return n;
}

}  // namespace ftstune::exec::detail
