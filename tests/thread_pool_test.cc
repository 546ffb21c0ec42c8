#include "hrc/base/thread_pool.h"

#include <gtest/gtest.h>
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace hrc {
namespace {

// an exception type of the tests, carrying the index that threw
struct JobError : std::runtime_error {
  explicit JobError(int i) : std::runtime_error("job " + std::to_string(i)), index(i) {}
  int index;
};

// waits until `ready()` holds (or a generous timeout, so a broken pool fails instead of
// hanging); returns whether it held
template <typename Ready>
bool WaitUntil(const Ready& ready) {
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!ready()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::yield();
  }
  return true;
}

// waits until `count` reaches `target`; returns whether it did
bool WaitFor(const std::atomic<int>& count, int target) {
  return WaitUntil([&] { return count.load() >= target; });
}

// the kernel's id of the calling thread
pid_t ThreadId() { return static_cast<pid_t>(syscall(SYS_gettid)); }

// runs one loop of size() jobs that each wait until all have started, so that every thread of
// `pool` runs one; returns the kernel ids of its workers 1 .. size() - 1 (worker 0 is the caller)
std::vector<pid_t> WorkerThreadIds(ThreadPool* pool) {
  std::vector<pid_t> ids(pool->size(), 0);
  std::atomic<int> started{0};
  pool->ParallelFor(pool->size(), [&](int, int worker) {
    started.fetch_add(1);
    if (WaitFor(started, pool->size())) ids[worker] = ThreadId();
  });
  ids.erase(ids.begin());
  return ids;
}

// whether thread `id` of this process is blocked on a condition variable: asleep in a futex
// FUTEX_WAIT_BITSET call, which std::condition_variable::wait becomes on Linux (a contended mutex
// sleeps in a plain FUTEX_WAIT, a spinning thread is in no call), as /proc/self/task/ID/syscall
// shows: the call's number and its arguments (the futex's address, its operation, ...)
bool BlockedOnConditionVariable(pid_t id) {
  std::ifstream in("/proc/self/task/" + std::to_string(id) + "/syscall");
  long number = -1;
  std::string address, operation;
  if (!(in >> number >> address >> operation) || number != SYS_futex) return false;
  return (std::stol(operation, nullptr, 16) & FUTEX_CMD_MASK) == FUTEX_WAIT_BITSET;
}

// whether every thread of `ids` is blocked on a condition variable
bool AllBlocked(const std::vector<pid_t>& ids) {
  return std::all_of(ids.begin(), ids.end(), BlockedOnConditionVariable);
}

// whether thread `id` of this process still exists
bool ThreadExists(pid_t id) {
  return std::filesystem::exists("/proc/self/task/" + std::to_string(id));
}

TEST(ThreadPoolTest, SizeCountsTheCallingThread) {
  EXPECT_EQ(ThreadPool(1).size(), 1);
  EXPECT_EQ(ThreadPool(3).size(), 3);
  const int hardware = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(ThreadPool(0).size(), hardware);
  EXPECT_EQ(ThreadPool(-2).size(), hardware);
}

TEST(ThreadPoolTest, EveryIndexRunsExactlyOnceWithWorkerIdsInRange) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    for (int n : {0, 1, threads - 1, threads, threads + 1, 3 * threads + 1, 1000}) {
      std::vector<std::atomic<int>> runs(n);
      std::atomic<int> bad_worker{0};
      pool.ParallelFor(n, [&](int i, int worker) {
        runs[i].fetch_add(1);
        if (worker < 0 || worker >= pool.size()) bad_worker.fetch_add(1);
      });
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(runs[i].load(), 1)
            << "index " << i << " of " << n << ", " << threads << " threads";
      }
      EXPECT_EQ(bad_worker.load(), 0) << n << " jobs, " << threads << " threads";
    }
  }
}

TEST(ThreadPoolTest, ResultsWrittenByIndexDoNotDependOnTheThreadCount) {
  // a deterministic, uneven amount of work per index
  auto work = [](int i) {
    uint64_t x = 0x9e3779b97f4a7c15ULL * (i + 1);
    for (int k = 0; k < 100 * (i % 7 + 1); ++k)
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return x;
  };
  std::vector<std::vector<uint64_t>> results;
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    std::vector<uint64_t> out(257);
    for (int repeat = 0; repeat < 3; ++repeat) {
      pool.ParallelFor(static_cast<int>(out.size()), [&](int i, int) { out[i] = work(i); });
    }
    results.push_back(out);
  }
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]);
}

TEST(ThreadPoolTest, JobsRunConcurrentlyOnDistinctWorkers) {
  // every job waits until all have started, so each must be on its own thread
  ThreadPool pool(4);
  std::atomic<int> started{0};
  std::vector<int> worker_of(4, -1);
  std::vector<std::thread::id> thread_of(4);
  pool.ParallelFor(4, [&](int i, int worker) {
    started.fetch_add(1);
    ASSERT_TRUE(WaitFor(started, 4)) << "jobs did not run concurrently";
    worker_of[i] = worker;
    thread_of[i] = std::this_thread::get_id();
  });
  std::sort(worker_of.begin(), worker_of.end());
  EXPECT_EQ(worker_of, (std::vector<int>{0, 1, 2, 3}));
  std::sort(thread_of.begin(), thread_of.end());
  EXPECT_EQ(std::unique(thread_of.begin(), thread_of.end()), thread_of.end());
}

TEST(ThreadPoolTest, WorkerExceptionReachesTheCallerAndThePoolStaysUsable) {
  ThreadPool pool(4);
  const std::thread::id caller = std::this_thread::get_id();
  for (int repeat = 0; repeat < 5; ++repeat) {
    // all four jobs run at once, so worker 1 is a worker thread, not the caller
    std::atomic<int> started{0};
    std::atomic<bool> thrown_off_caller{false};
    try {
      pool.ParallelFor(4, [&](int i, int worker) {
        started.fetch_add(1);
        if (!WaitFor(started, 4)) return;
        if (worker == 1) {
          thrown_off_caller.store(std::this_thread::get_id() != caller);
          throw JobError(i);
        }
      });
      ADD_FAILURE() << "no exception reached the caller";
    } catch (const JobError& e) {
      EXPECT_GE(e.index, 0);
      EXPECT_LT(e.index, 4);
      EXPECT_EQ(std::string(e.what()), "job " + std::to_string(e.index));
    }
    EXPECT_TRUE(thrown_off_caller.load());

    // the next loop runs every index
    std::vector<std::atomic<int>> runs(100);
    pool.ParallelFor(100, [&](int i, int) { runs[i].fetch_add(1); });
    for (int i = 0; i < 100; ++i) EXPECT_EQ(runs[i].load(), 1) << i;
  }
}

TEST(ThreadPoolTest, TheLowestThrowingIndexWins) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    for (int repeat = 0; repeat < 20; ++repeat) {
      std::vector<std::atomic<int>> runs(200);
      // the first time on several threads, the lowest thrower throws only after a higher index
      // has thrown (another thread claims 18 while 17 runs); later, all throw at once
      const bool higher_first = repeat == 0 && threads > 1;
      std::atomic<bool> higher_thrown{false};
      try {
        pool.ParallelFor(200, [&](int i, int) {
          runs[i].fetch_add(1);
          if (i == 17) {
            if (higher_first) {
              EXPECT_TRUE(WaitUntil([&] { return higher_thrown.load(); })) << threads;
            }
            throw JobError(i);
          }
          if (i == 18 || i == 42 || i == 199) {
            higher_thrown.store(true);
            throw JobError(i);
          }
        });
        ADD_FAILURE() << "no exception reached the caller";
      } catch (const JobError& e) {
        EXPECT_EQ(e.index, 17) << threads << " threads";
      }
      if (higher_first) {
        EXPECT_TRUE(higher_thrown.load());
      }
      // as in a sequential loop, every index below the thrower has run, once
      for (int i = 0; i <= 17; ++i) EXPECT_EQ(runs[i].load(), 1) << i;
      for (int i = 18; i < 200; ++i) EXPECT_LE(runs[i].load(), 1) << i;
    }
  }
}

TEST(ThreadPoolTest, ExceptionsOtherThanStdExceptionReachTheCaller) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.ParallelFor(10,
                                [](int i, int) {
                                  if (i == 3) throw 42;
                                }),
               int);
}

TEST(ThreadPoolTest, NestedParallelForRunsInlineAndCompletes) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    constexpr int kOuter = 16, kInner = 9;
    std::vector<std::vector<int>> runs(kOuter, std::vector<int>(kInner, 0));
    std::atomic<int> wrong_worker{0};
    pool.ParallelFor(kOuter, [&](int i, int worker) {
      const std::thread::id outer_thread = std::this_thread::get_id();
      pool.ParallelFor(kInner, [&](int j, int inner_worker) {
        if (inner_worker != worker || std::this_thread::get_id() != outer_thread) {
          wrong_worker.fetch_add(1);
        }
        ++runs[i][j];
      });
    });
    for (int i = 0; i < kOuter; ++i) {
      EXPECT_EQ(runs[i], std::vector<int>(kInner, 1)) << "outer index " << i;
    }
    EXPECT_EQ(wrong_worker.load(), 0);
  }
}

TEST(ThreadPoolTest, NestedExceptionPropagatesThroughTheOuterLoop) {
  ThreadPool pool(2);
  try {
    pool.ParallelFor(4, [&](int i, int) {
      pool.ParallelFor(3, [&](int j, int) {
        if (i == 2 && j == 1) throw JobError(10 * i + j);
      });
    });
    ADD_FAILURE() << "no exception reached the caller";
  } catch (const JobError& e) {
    EXPECT_EQ(e.index, 21);
  }
}

TEST(ThreadPoolTest, LoopsOfAnotherPoolFromInsideJobsAreSerialized) {
  ThreadPool outer(2), inner(2);
  std::vector<std::vector<int>> runs(8, std::vector<int>(5, 0));
  outer.ParallelFor(8,
                    [&](int i, int) { inner.ParallelFor(5, [&](int j, int) { ++runs[i][j]; }); });
  for (int i = 0; i < 8; ++i) EXPECT_EQ(runs[i], std::vector<int>(5, 1)) << i;
}

TEST(ThreadPoolTest, ManyShortLoopsInQuickSuccession) {
  // the per-decision pattern of VecEnv: many tiny loops, each handed off and collected
  ThreadPool pool(4);
  std::vector<int64_t> sums(4, 0);
  for (int step = 0; step < 20000; ++step) {
    pool.ParallelFor(4, [&](int i, int) { sums[i] += step + i; });
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(sums[i], int64_t{20000} * 19999 / 2 + int64_t{20000} * i) << i;
  }
}

TEST(ThreadPoolTest, DestructionWithIdleWorkersIsClean) {
  // never used
  for (int k = 0; k < 20; ++k) ThreadPool pool(4);
  // used, then destroyed while the workers spin
  for (int k = 0; k < 20; ++k) {
    ThreadPool pool(4);
    std::atomic<int> count{0};
    pool.ParallelFor(8, [&](int, int) { count.fetch_add(1); });
    EXPECT_EQ(count.load(), 8);
  }
  // used, then destroyed after the workers blocked on their condition variable: a loop on
  // every thread gives the workers' ids, then the idle workers spin a while and block
  std::vector<pid_t> workers;
  {
    ThreadPool pool(4);
    workers = WorkerThreadIds(&pool);
    ASSERT_EQ(workers.size(), 3u);
    ASSERT_EQ(std::count(workers.begin(), workers.end(), 0), 0) << "jobs did not run concurrently";
    ASSERT_TRUE(WaitUntil([&] { return AllBlocked(workers); }))
        << "the idle workers never blocked on their condition variable";
    // a loop wakes the blocked workers: the same threads run it, each one job, and while they
    // run it none is blocked (the observable tells the two states apart)
    EXPECT_EQ(WorkerThreadIds(&pool), workers);
    std::atomic<int> started{0};
    std::atomic<bool> release{false};
    std::atomic<int> blocked_while_running{-1};
    pool.ParallelFor(4, [&](int, int worker) {
      started.fetch_add(1);
      if (worker == 0) {
        if (WaitFor(started, 4)) {
          blocked_while_running = static_cast<int>(
              std::count_if(workers.begin(), workers.end(), BlockedOnConditionVariable));
        }
        release.store(true);
      } else {
        WaitUntil([&] { return release.load(); });
      }
    });
    EXPECT_EQ(blocked_while_running.load(), 0);
    ASSERT_TRUE(WaitUntil([&] { return AllBlocked(workers); }));
    for (pid_t id : workers) EXPECT_TRUE(ThreadExists(id)) << id;
  }
  // the destructor woke and joined them (a hang fails by the test's timeout)
  for (pid_t id : workers) EXPECT_FALSE(ThreadExists(id)) << id;
}

}  // namespace
}  // namespace hrc
