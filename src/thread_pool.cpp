#include "src/thread_pool.hpp"

#include <algorithm>

namespace ftstune {

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < std::max(1, threads); ++i) workers_.emplace_back([this] { work(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::work() {
  long seen = 0;
  for (;;) {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    while (next_ < n_) {
      const int i = next_++;
      ++busy_;
      lock.unlock();
      (*job_)(i);
      lock.lock();
      --busy_;
    }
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
  ++generation_;
  cv_.notify_all();
  while (next_ < n_) {  // the calling thread works too
    const int i = next_++;
    ++busy_;
    lock.unlock();
    f(i);
    lock.lock();
    --busy_;
  }
  done_cv_.wait(lock, [&] { return busy_ == 0 && next_ >= n_; });
  job_ = nullptr;
  n_ = 0;
}

}  // namespace ftstune
