// thread_pool.hpp: worker threads that a caller creates, owns and lends to core's batch functions.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace augur {

/// A fixed set of worker threads, started by the constructor and joined by the destructor, that
/// core's batch functions (log_likelihoods, baum_welch, their density forms) run their work on
/// when the caller passes one. Core itself never keeps threads: a function given only a thread
/// count makes a pool for that call and joins it before it returns.
///
/// run(count, task) runs task() once on each of `count` threads, the calling thread being one of
/// them, and returns when every one has returned; the tasks share their work through their own
/// counters, so results never depend on which thread ran what. A pool of size() = T serves up to
/// T at once (T − 1 workers plus the caller).
///
/// @pre run() is not called from inside a task of the same pool; calls from several threads are
///      serialised (one run at a time).
/// @throws std::invalid_argument from the constructor when threads < 1. An exception thrown by a
///         task is rethrown by run() once every task has returned (the first one, if several).
///
/// Example:
///   augur::ThreadPool pool(2);                      // once, e.g. at start-up
///   auto scores = augur::log_likelihoods(hmm, sequences, pool);
///   augur::BaumWelchOptions options;
///   options.pool = &pool;                           // the same threads, every iteration
class ThreadPool {
 public:
  /// A pool of `threads` threads in all: the caller of run() and threads − 1 workers.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// The threads a run() may use, the calling thread included.
  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs task() on min(count, size()) threads (at least the calling thread) and waits for all.
  void run(int count, const std::function<void()>& task);

 private:
  void work_loop(int index);

  std::vector<std::thread> workers_;
  std::mutex run_mutex_;  ///< one run() at a time
  std::mutex mutex_;      ///< guards everything below
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void()>* task_ = nullptr;
  int active_ = 0;              ///< workers that take part in the current run
  int running_ = 0;             ///< of those, the ones not yet finished
  std::size_t generation_ = 0;  ///< counts runs, so a worker takes each run once
  bool stopping_ = false;
  std::exception_ptr error_;
};

}  // namespace augur
