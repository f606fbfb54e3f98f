#pragma once
// A small fixed thread pool for independent rollouts (scenarios, Monte Carlo runs,
// bisection probes). parallel_for(n, f) runs f(i) for i in [0, n) on the pool and the
// calling thread; callers write results by index, so outcomes never depend on the
// number of threads.

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ftstune {

/// A fixed pool of worker threads running parallel_for(n, f): f(i) for i in [0, n).
class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  void parallel_for(int n, const std::function<void(int)>& f);

 private:
  void work();
  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable cv_, done_cv_;
  const std::function<void(int)>* job_ = nullptr;
  int n_ = 0, next_ = 0, busy_ = 0;
  long generation_ = 0;
  bool stop_ = false;
};

}  // namespace ftstune
