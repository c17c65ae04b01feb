// A fixed set of worker threads for rollouts (`clothmpc learn -j N`).
#ifndef CLOTHMPC_LEARN_THREAD_POOL_H_
#define CLOTHMPC_LEARN_THREAD_POOL_H_

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace clothmpc::learn {

/// Runs `job(i, worker)` for i in [0, n) on `num_workers` threads; worker w is always the same
/// thread, so a caller can keep one model instance per worker. Not reentrant: one ForEach at a
/// time, called from one thread.
class ThreadPool final {
 public:
  /// @pre num_workers >= 1. With 1 worker the jobs run on the calling thread.
  explicit ThreadPool(int num_workers);
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ~ThreadPool();

  int num_workers() const { return num_workers_; }

  /// Blocks until every job ran. The first exception a job threw is rethrown here (the other
  /// jobs still run to the end).
  void ForEach(int n, const std::function<void(int index, int worker)>& job);

 private:
  void Work(int worker);

  int num_workers_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int, int)>* job_ = nullptr;
  int total_ = 0, next_ = 0, finished_ = 0;
  long generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace clothmpc::learn

#endif  // CLOTHMPC_LEARN_THREAD_POOL_H_
