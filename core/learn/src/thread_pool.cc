#include "clothmpc/learn/thread_pool.h"

namespace clothmpc::learn {

ThreadPool::ThreadPool(int num_workers) : num_workers_(num_workers < 1 ? 1 : num_workers) {
  // Worker 0 is the calling thread; the others wait for work.
  for (int w = 1; w < num_workers_; ++w) threads_.emplace_back([this, w] { Work(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void ThreadPool::ForEach(int n, const std::function<void(int, int)>& job) {
  if (n <= 0) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &job;
    total_ = n;
    next_ = 0;
    finished_ = 0;
    error_ = nullptr;
    ++generation_;
  }
  wake_.notify_all();
  Work(0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return finished_ == total_; });
  job_ = nullptr;
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::Work(int worker) {
  long seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (worker != 0) {
      wake_.wait(lock, [&] { return stop_ || (generation_ != seen && job_ != nullptr && next_ < total_); });
      if (stop_) return;
      seen = generation_;
    }
    while (job_ != nullptr && next_ < total_) {
      const int i = next_++;
      const auto* job = job_;
      lock.unlock();
      try {
        (*job)(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> error_lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
      lock.lock();
      if (++finished_ == total_) done_.notify_all();
    }
    if (worker == 0) return;
  }
}

}  // namespace clothmpc::learn
