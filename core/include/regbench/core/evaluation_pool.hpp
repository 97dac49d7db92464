#pragma once
// Parallel evaluation: a pool of threads − 1 workers that lives for one run (of a population
// method, ml-track's solver, a model selection); the calling thread works too.
// Workers take indices by an atomic counter and each job writes only its own slot, so the outcome
// does not depend on the schedule; the caller consumes the slots in index order. An exception in a
// job is rethrown on the calling thread after the round.
#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace regbench {

class EvaluationPool {
 public:
  explicit EvaluationPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work(); });
  }
  ~EvaluationPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  EvaluationPool(const EvaluationPool&) = delete;
  EvaluationPool& operator=(const EvaluationPool&) = delete;

  void run(int n, const std::function<void(int)>& job) {
    if (workers_.empty() || n <= 1) {
      for (int i = 0; i < n; ++i) job(i);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      n_ = n;
      next_.store(0);
      busy_ = static_cast<int>(workers_.size());
      ++round_;
    }
    wake_.notify_all();
    drain(job, n);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return busy_ == 0; });
    job_ = nullptr;
    if (error_) {
      auto e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  void drain(const std::function<void(int)>& job, int n) {
    for (;;) {
      const int i = next_.fetch_add(1);
      if (i >= n) return;
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }
  void work() {
    long seen = 0;
    for (;;) {
      const std::function<void(int)>* job = nullptr;
      int n = 0;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || round_ != seen; });
        if (stop_) return;
        seen = round_;
        job = job_;
        n = n_;
      }
      drain(*job, n);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--busy_ == 0) done_.notify_one();
      }
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* job_ = nullptr;
  int n_ = 0;
  int busy_ = 0;
  long round_ = 0;
  bool stop_ = false;
  std::atomic<int> next_{0};
  std::exception_ptr error_;
};

}  // namespace regbench
