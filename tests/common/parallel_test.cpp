// ParallelFor runs each index once on workers whose indices stay in range and never run two
// pieces at once; a TaskGroup runs the tasks its tasks add; both hand the first exception back.
#include "identify/common/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace identify {
namespace {

TEST(ParallelFor, RunsEachIndexExactlyOnce) {
  for (int threads : {0, 1, 2, 5}) {
    for (int count : {0, 1, 3, 100}) {
      std::vector<std::atomic<int>> runs(static_cast<size_t>(count));
      ParallelFor(count, threads, [&](int i) { ++runs[static_cast<size_t>(i)]; });
      for (int i = 0; i < count; ++i)
        EXPECT_EQ(runs[static_cast<size_t>(i)].load(), 1) << "i " << i << ", threads " << threads;
    }
  }
}

TEST(ParallelFor, WorkerIndicesAreInRangeAndEachRunsOnePieceAtATime) {
  const int count = 200, threads = 3;
  const int workers = ParallelWorkers(count, threads);
  ASSERT_EQ(workers, 3);
  std::vector<std::atomic<int>> busy(static_cast<size_t>(workers)), runs(static_cast<size_t>(count));
  std::atomic<bool> in_range{true}, exclusive{true};
  // A scratch buffer per worker, as the fit keeps a solver workspace per worker.
  std::vector<std::vector<int>> scratch(static_cast<size_t>(workers));
  ParallelFor(count, threads, [&](int i, int worker) {
    if (worker < 0 || worker >= workers) {
      in_range = false;
      return;
    }
    if (busy[static_cast<size_t>(worker)]++ != 0) exclusive = false;
    scratch[static_cast<size_t>(worker)].push_back(i);  // unsynchronised: safe only if exclusive
    ++runs[static_cast<size_t>(i)];
    --busy[static_cast<size_t>(worker)];
  });
  EXPECT_TRUE(in_range.load());
  EXPECT_TRUE(exclusive.load());
  size_t total = 0;
  for (const auto& s : scratch) total += s.size();
  EXPECT_EQ(total, static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) EXPECT_EQ(runs[static_cast<size_t>(i)].load(), 1);
}

TEST(ParallelFor, NeverMoreWorkersThanPieces) {
  EXPECT_EQ(ParallelWorkers(2, 8), 2);
  EXPECT_EQ(ParallelWorkers(0, 8), 1);
  EXPECT_EQ(ParallelWorkers(10, 1), 1);
  EXPECT_GE(ParallelWorkers(10, 0), 1);
  int worker_seen = -1;
  ParallelFor(1, 4, [&](int, int worker) { worker_seen = worker; });
  EXPECT_EQ(worker_seen, 0);
}

TEST(ParallelFor, RethrowsTheFirstExceptionAfterEveryWorkerStopped) {
  std::atomic<int> runs{0};
  EXPECT_THROW(ParallelFor(50, 2,
                           [&](int i) {
                             ++runs;
                             if (i == 3) throw std::runtime_error("piece 3");
                           }),
               std::runtime_error);
  EXPECT_GE(runs.load(), 4);
  EXPECT_LE(runs.load(), 50);
}

TEST(TaskGroup, RunsTheTasksThatTasksAdd) {
  for (int threads : {1, 2, 4}) {
    TaskGroup group;
    std::atomic<int> leaves{0}, all{0};
    // A tree: each of 3 roots adds 4 children, each child 5 grandchildren.
    for (int r = 0; r < 3; ++r)
      group.Add([&] {
        ++all;
        for (int c = 0; c < 4; ++c)
          group.Add([&] {
            ++all;
            for (int g = 0; g < 5; ++g)
              group.Add([&] {
                ++all;
                ++leaves;
              });
          });
      });
    group.Run(threads);
    EXPECT_EQ(leaves.load(), 3 * 4 * 5) << "threads " << threads;
    EXPECT_EQ(all.load(), 3 + 3 * 4 + 3 * 4 * 5) << "threads " << threads;
  }
}

TEST(TaskGroup, AnEmptyGroupReturnsAtOnce) {
  TaskGroup group;
  group.Run(2);
  SUCCEED();
}

TEST(TaskGroup, RethrowsTheFirstExceptionAndSkipsTheTasksNotStarted) {
  TaskGroup group;
  std::atomic<int> runs{0};
  group.Add([&] {
    ++runs;
    throw std::runtime_error("first");
  });
  for (int k = 0; k < 10; ++k) group.Add([&] { ++runs; });
  EXPECT_THROW(group.Run(1), std::runtime_error);
  EXPECT_EQ(runs.load(), 1);  // one worker: the first task threw before any other started
}

}  // namespace
}  // namespace identify
