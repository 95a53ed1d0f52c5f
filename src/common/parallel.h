// Worker threads for the encoder and the converter (gltf-tdct -j N). Header-only.
//
// Determinism: callers split work so that every element is computed by the same operations in the same order
// whatever the split (independent elements, or independent tasks whose results are combined in task order on
// the calling thread); the bytes written then do not depend on the thread count.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace tdct {

namespace parallel_detail {
inline std::atomic<unsigned>& configured() {
  static std::atomic<unsigned> threads{0};
  return threads;
}
// Set inside a worker: nested parallel calls run serially there instead of multiplying the threads.
inline bool& in_worker() {
  thread_local bool inside = false;
  return inside;
}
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

// The threads a parallel call may use from here (1 inside a worker).
inline unsigned thread_count() {
  if (parallel_detail::in_worker()) return 1;
  const unsigned n = parallel_detail::configured();
  if (n) return n;
  return std::max(1u, std::thread::hardware_concurrency());
}

// Runs every task, on up to thread_count() threads (the caller's included); rethrows the exception of the
// lowest-numbered task that threw, after all have finished.
inline void parallel_invoke(const std::vector<std::function<void()>>& tasks) {
  const size_t workers = std::min<size_t>(thread_count(), tasks.size());
  std::vector<std::exception_ptr> errors(tasks.size());
  auto run = [&](size_t i) {
    try {
      tasks[i]();
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  if (workers <= 1) {
    for (size_t i = 0; i < tasks.size(); ++i) run(i);
  } else {
    std::atomic<size_t> next{0};
    auto drain = [&] {
      const bool was = parallel_detail::in_worker();
      parallel_detail::in_worker() = true;
      for (size_t i; (i = next.fetch_add(1)) < tasks.size();) run(i);
      parallel_detail::in_worker() = was;
    };
    std::vector<std::thread> threads;
    for (size_t w = 1; w < workers; ++w) threads.emplace_back(drain);
    drain();
    for (std::thread& t : threads) t.join();
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// fn(begin, end) over contiguous chunks of [0, n) of at least `grain` elements, on up to thread_count() threads.
template <class Fn>
void parallel_for(size_t n, size_t grain, Fn fn) {
  if (n == 0) return;
  const size_t chunks = std::min<size_t>(thread_count(), std::max<size_t>(1, n / std::max<size_t>(grain, 1)));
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
