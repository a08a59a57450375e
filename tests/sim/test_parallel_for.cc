// parallel_for (sim/parallel_for.hpp), the pool under validate, the tuning cost and compare:
//   every index runs exactly once, on any number of threads;
//   the error rethrown is the lowest failing index's, even when a higher index fails first;
//   after a failure no further index is taken.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "quadtune/sim/parallel_for.hpp"

namespace quadtune {
namespace {

TEST(ParallelFor, RunsEveryIndexOnceOnAnyNumberOfThreads) {
  for (int threads : {1, 2, 3, 8, 200}) {
    std::vector<std::atomic<int>> runs(97);
    parallel_for(97, threads, [&](int i) { ++runs[static_cast<std::size_t>(i)]; });
    for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i], 1) << "index " << i << ", " << threads << " threads";
  }
  int calls = 0;
  parallel_for(0, 4, [&](int) { ++calls; });
  EXPECT_EQ(calls, 0);
}

// Index 5 throws at once, index 3 only after 5 has thrown: the error is still 3's, every time.
TEST(ParallelFor, RethrowsTheLowestFailingIndexWhateverFailsFirst) {
  for (int round = 0; round < 20; ++round) {
    std::atomic<bool> five_threw{false};
    try {
      parallel_for(8, 2, [&](int i) {
        if (i == 3) {
          while (!five_threw) std::this_thread::sleep_for(std::chrono::microseconds(50));
          throw std::runtime_error("scenario 3");
        }
        if (i == 5) {
          five_threw = true;
          throw std::runtime_error("scenario 5");
        }
      });
      FAIL() << "no error rethrown";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "scenario 3") << "round " << round;
    }
  }
}

TEST(ParallelFor, TakesNoFurtherIndexAfterAFailure) {
  std::atomic<int> ran{0};
  EXPECT_THROW(parallel_for(1000, 2,
                            [&](int i) {
                              ++ran;
                              if (i == 0) throw std::runtime_error("scenario 0");
                              std::this_thread::sleep_for(std::chrono::milliseconds(1));
                            }),
               std::runtime_error);
  // The other worker finishes the index it holds and may take one more before it sees the failure.
  EXPECT_LE(ran, 3);
}

}  // namespace
}  // namespace quadtune
