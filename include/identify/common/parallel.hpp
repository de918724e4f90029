// Runs independent pieces of work on all cores (the machine has few; a pool per call is cheap
// next to the fits it runs). The one mechanism of the tool's parallel work:
//
//   ParallelFor  a loop whose iterations are independent; each i runs exactly once, on one of
//                ParallelWorkers(count, threads) workers, and a body that takes the worker's index
//                can keep scratch space per worker (one solver workspace each, reused from one i to
//                the next);
//   TaskGroup    tasks that may add more tasks (a fit whose end releases the fits that wait on it).
//
// Which worker runs which piece is left to timing: a result stays deterministic as long as each
// piece writes only its own slot and reads what no other piece writes meanwhile. The first
// exception a piece throws is rethrown in the caller once every worker has stopped (the pieces
// not yet started are skipped).
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace identify {

/// The threads `threads` asks for: itself if positive, else every core (at least one).
inline int ResolveThreads(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

/// The workers ParallelFor runs `count` pieces on with `threads` threads (0: all cores): never
/// more than there are pieces, at least one. Worker indices are 0 .. ParallelWorkers - 1.
inline int ParallelWorkers(int count, int threads) { return std::max(1, std::min(ResolveThreads(threads), count)); }

/// Calls body(i, worker) for i in [0, count) on ParallelWorkers(count, threads) workers, each i
/// exactly once; `worker` is the index of the worker that runs it (no two run the same worker
/// index at once). With one worker everything runs in the calling thread.
inline void ParallelFor(int count, int threads, const std::function<void(int index, int worker)>& body) {
  const int workers = ParallelWorkers(count, threads);
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&](int worker) {
    for (int i; (i = next++) < count;) {
      try {
        body(i, worker);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;  // the pieces not yet started are skipped
      }
    }
  };
  if (workers == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work, w);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

/// Calls body(i) for i in [0, count) on `threads` threads (0: all cores), each i exactly once.
inline void ParallelFor(int count, int threads, const std::function<void(int index)>& body) {
  ParallelFor(count, threads, [&](int i, int) { body(i); });
}

/// Tasks run by a few workers, first added first started, where a task may add more tasks (to
/// the group it runs in, captured by reference): Run returns once every task, those added on the
/// way included, has run.
class TaskGroup {
 public:
  using Task = std::function<void()>;

  /// Queues `task`; from any thread, before or during Run.
  void Add(Task task) {
    const std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(task));
    ++outstanding_;
    ready_.notify_one();
  }

  /// Runs the queued tasks and those they add on `threads` workers (0: all cores; with one, in the
  /// calling thread) until none is left.
  void Run(int threads) {
    const int workers = ResolveThreads(threads);
    if (workers == 1) {
      Work();
    } else {
      std::vector<std::thread> pool;
      for (int w = 0; w < workers; ++w) pool.emplace_back([this] { Work(); });
      for (auto& t : pool) t.join();
    }
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  // Takes tasks until the queue is empty and no running task can add another.
  void Work() {
    for (;;) {
      Task task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait(lock, [this] { return !queue_.empty() || outstanding_ == 0; });
        if (queue_.empty()) return;
        task = std::move(queue_.front());
        queue_.pop_front();
      }
      std::exception_ptr error;
      try {
        task();
      } catch (...) {
        error = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex_);
      if (error) {
        if (!error_) error_ = error;
        outstanding_ -= static_cast<int>(queue_.size());  // the tasks not yet started are skipped
        queue_.clear();
      }
      if (--outstanding_ == 0) ready_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Task> queue_;
  int outstanding_ = 0;  // queued or running
  std::exception_ptr error_;
};

}  // namespace identify
