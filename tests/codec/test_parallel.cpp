// parallel.h: every index once, nested calls, the lowest-numbered task's exception, the scoped thread count.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "common/parallel.h"

namespace {

TEST(Parallel, ForVisitsEveryIndexOnceWhateverTheThreads) {
  for (unsigned threads : {1u, 2u, 3u, 8u}) {
    tdct::ScopedThreadCount scope(threads);
    for (size_t n : {size_t(0), size_t(1), size_t(7), size_t(1000), size_t(100003)}) {
      std::vector<int> hits(n, 0);
      tdct::parallel_for(n, 16, [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) ++hits[i];
      });
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i], 1) << "n " << n << " threads " << threads << " index " << i;
    }
  }
}

TEST(Parallel, NestedCallsRunEveryTask) {
  tdct::ScopedThreadCount scope(3);
  std::atomic<int> sum{0};
  std::vector<std::function<void()>> outer;
  for (int t = 0; t < 5; ++t)
    outer.emplace_back([&, t] {
      tdct::parallel_for(100 * (t + 1), 1, [&](size_t b, size_t e) { sum += int(e - b); });
    });
  tdct::parallel_invoke(outer);
  EXPECT_EQ(sum.load(), 100 * (1 + 2 + 3 + 4 + 5));
}

TEST(Parallel, RethrowsTheLowestTasksExceptionAfterAllRan) {
  tdct::ScopedThreadCount scope(2);
  std::atomic<int> ran{0};
  std::vector<std::function<void()>> tasks;
  for (int t = 0; t < 6; ++t)
    tasks.emplace_back([&, t] {
      ++ran;
      if (t == 2 || t == 4) throw std::runtime_error("task " + std::to_string(t));
    });
  try {
    tdct::parallel_invoke(tasks);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 2");
  }
  EXPECT_EQ(ran.load(), 6);
}

TEST(Parallel, ScopedThreadCountRestoresThePreviousOne) {
  tdct::set_thread_count(5);
  {
    tdct::ScopedThreadCount scope(1);
    EXPECT_EQ(tdct::thread_count(), 1u);
  }
  EXPECT_EQ(tdct::thread_count(), 5u);
  tdct::set_thread_count(0);
  EXPECT_GE(tdct::thread_count(), 1u);
}

}  // namespace
