// Worker threads for the encoder and the converter (gltf-tdct -j N). Header-only.
//
// Determinism: callers split work so that every element is computed by the same operations in the same order
// whatever the split (independent elements, or independent tasks whose results are combined in task order on
// the calling thread); the bytes written then do not depend on the thread count.
//
// One pool of threads - 1 workers serves every parallel call, nested ones included: a task that itself calls
// parallel_for offers its sub-tasks to idle workers (so a large task late in a list does not leave the others
// idle), and the caller always works on its own tasks, so a call never waits for a thread that is not working.
#pragma once
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace tdct {

namespace parallel_detail {

inline std::atomic<unsigned>& configured() {
  static std::atomic<unsigned> threads{0};
  return threads;
}

class Pool {
 public:
  static Pool& instance() {
    static Pool pool;
    return pool;
  }

  // Runs every task with up to `threads` threads (the caller's included).
  void run(const std::vector<std::function<void()>>& tasks, size_t threads, std::vector<std::exception_ptr>& errors) {
    Job job{&tasks, &errors};
    if (threads > 1 && tasks.size() > 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      while (workers_.size() + 1 < threads) workers_.emplace_back([this] { work(); });
      job.helpers_allowed = std::min(threads, tasks.size()) - 1;
      open_.push_back(&job);
      wake_.notify_all();
    }
    drain(job);
    std::unique_lock<std::mutex> lock(mutex_);
    open_.erase(std::remove(open_.begin(), open_.end(), &job), open_.end());
    // Helpers still inside drain() touch the job: wait for them too before it goes out of scope.
    finished_.wait(lock, [&] { return job.done == tasks.size() && job.helpers == 0; });
  }

  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
      wake_.notify_all();
    }
    for (std::thread& t : workers_) t.join();
  }

 private:
  struct Job {
    const std::vector<std::function<void()>>* tasks;
    std::vector<std::exception_ptr>* errors;
    std::atomic<size_t> next{0};
    size_t done = 0;            // under mutex_
    size_t helpers_allowed = 0, helpers = 0;  // under mutex_
  };

  // Claims and runs the job's tasks until none is left.
  void drain(Job& job) {
    for (size_t i; (i = job.next.fetch_add(1)) < job.tasks->size();) {
      try {
        (*job.tasks)[i]();
      } catch (...) {
        (*job.errors)[i] = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (++job.done == job.tasks->size()) finished_.notify_all();
    }
  }

  // The most recent open job with tasks left and room for a helper (the innermost nested call first).
  Job* pick() {
    for (auto it = open_.rbegin(); it != open_.rend(); ++it)
      if ((*it)->next.load() < (*it)->tasks->size() && (*it)->helpers < (*it)->helpers_allowed) return *it;
    return nullptr;
  }

  void work() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      Job* job = nullptr;
      wake_.wait(lock, [&] { return stopping_ || (job = pick()) != nullptr; });
      if (stopping_) return;
      ++job->helpers;
      lock.unlock();
      drain(*job);
      lock.lock();
      if (--job->helpers == 0) finished_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::vector<std::thread> workers_;
  std::vector<Job*> open_;
  bool stopping_ = false;
};

}  // namespace parallel_detail

// 0 = every hardware thread (the default).
inline void set_thread_count(unsigned threads) { parallel_detail::configured() = threads; }

// Sets the thread count for a scope (a library call's option) and restores the previous one.
class ScopedThreadCount {
 public:
  explicit ScopedThreadCount(unsigned threads) : previous_(parallel_detail::configured().exchange(threads)) {}
  ~ScopedThreadCount() { parallel_detail::configured() = previous_; }
  ScopedThreadCount(const ScopedThreadCount&) = delete;
  ScopedThreadCount& operator=(const ScopedThreadCount&) = delete;

 private:
  unsigned previous_;
};

// The threads a parallel call may use.
inline unsigned thread_count() {
  const unsigned n = parallel_detail::configured();
  if (n) return n;
  return std::max(1u, std::thread::hardware_concurrency());
}

// Runs every task, on up to thread_count() threads (the caller's included); rethrows the exception of the
// lowest-numbered task that threw, after all have finished.
inline void parallel_invoke(const std::vector<std::function<void()>>& tasks) {
  std::vector<std::exception_ptr> errors(tasks.size());
  parallel_detail::Pool::instance().run(tasks, thread_count(), errors);
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// fn(begin, end) over contiguous chunks of [0, n) of at least `grain` elements, on up to thread_count() threads.
// Four chunks per thread: on a busy machine a thread that starts late leaves its share to the others.
template <class Fn>
void parallel_for(size_t n, size_t grain, Fn fn) {
  if (n == 0) return;
  const size_t threads = thread_count();
  const size_t chunks = threads <= 1 ? 1 : std::min<size_t>(4 * threads, std::max<size_t>(1, n / std::max<size_t>(grain, 1)));
  if (chunks <= 1) {
    fn(size_t(0), n);
    return;
  }
  std::vector<std::function<void()>> tasks;
  for (size_t c = 0; c < chunks; ++c) {
    const size_t begin = n * c / chunks, end = n * (c + 1) / chunks;
    tasks.emplace_back([&fn, begin, end] { fn(begin, end); });
  }
  parallel_invoke(tasks);
}

}  // namespace tdct
