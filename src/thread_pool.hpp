#pragma once
// A small fixed thread pool for independent rollouts (scenarios, Monte Carlo runs,
// bisection probes). parallel_for(n, f) runs f(i) for i in [0, n) on the pool and the
// calling thread; callers write results by index, so outcomes never depend on the
// number of threads. An exception thrown by f is carried to the caller of parallel_for
// (the first one; the remaining indices are skipped).

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ftstune {

/// The most threads any command starts: the hardware concurrency times 4 (a larger
/// request is an error, not a hang).
int max_threads();
/// `requested` threads, 0 meaning the hardware concurrency; throws UsageError
/// outside [0, max_threads()].
int thread_count(long requested);

/// A fixed pool of worker threads running parallel_for(n, f): f(i) for i in [0, n).
class ThreadPool {
 public:
  /// Throws std::runtime_error (naming the count) when the threads cannot be started.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  void parallel_for(int n, const std::function<void(int)>& f);

 private:
  void work();
  void stop_workers();
  void run_one(int i, std::unique_lock<std::mutex>& lock);
  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable cv_, done_cv_;
  const std::function<void(int)>* job_ = nullptr;
  int n_ = 0, next_ = 0, busy_ = 0;
  long generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace ftstune
