#include "src/thread_pool.hpp"
#include "src/errors.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <system_error>

namespace ftstune {

int max_threads() { return 4 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

int thread_count(long requested) {
  if (requested == 0) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (requested < 0 || requested > max_threads())
    throw UsageError("threads must be between 0 (all cores) and " + std::to_string(max_threads()) +
                                " (4 x the hardware concurrency); got " + std::to_string(requested));
  return static_cast<int>(requested);
}

ThreadPool::ThreadPool(int threads) {
  try {
    for (int i = 1; i < std::max(1, threads); ++i) workers_.emplace_back([this] { work(); });
  } catch (const std::system_error& e) {
    stop_workers();
    throw std::runtime_error("could not start " + std::to_string(threads) + " threads (" + e.what() +
                             "): ask for fewer with --threads");
  }
}

ThreadPool::~ThreadPool() { stop_workers(); }

void ThreadPool::stop_workers() {
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
  workers_.clear();
}

void ThreadPool::run_one(int i, std::unique_lock<std::mutex>& lock) {
  ++busy_;
  lock.unlock();
  std::exception_ptr err;
  try {
    (*job_)(i);
  } catch (...) {
    err = std::current_exception();
  }
  lock.lock();
  --busy_;
  if (err && !error_) {
    error_ = err;
    next_ = n_;  // skip what is left
  }
}

void ThreadPool::work() {
  long seen = 0;
  for (;;) {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    while (next_ < n_) run_one(next_++, lock);
    if (busy_ == 0) done_cv_.notify_all();
  }
}

void ThreadPool::parallel_for(int n, const std::function<void(int)>& f) {
  if (workers_.empty() || n <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  std::unique_lock<std::mutex> lock(m_);
  job_ = &f;
  n_ = n;
  next_ = 0;
  error_ = nullptr;
  ++generation_;
  cv_.notify_all();
  while (next_ < n_) run_one(next_++, lock);  // the calling thread works too
  done_cv_.wait(lock, [&] { return busy_ == 0 && next_ >= n_; });
  job_ = nullptr;
  n_ = 0;
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

}  // namespace ftstune
