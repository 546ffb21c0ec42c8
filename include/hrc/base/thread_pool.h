// A fixed pool of persistent worker threads that runs parallel loops (in the style of MuJoCo
// MPC's ThreadPool). Shared by the vectorized environment, evaluation and sweeps.
#ifndef HRC_BASE_THREAD_POOL_H_
#define HRC_BASE_THREAD_POOL_H_

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hrc {

// Runs loops of independent jobs on size() threads: the thread that calls ParallelFor takes
// part as worker 0, and size() - 1 persistent workers (ids 1 .. size() - 1) wait between calls.
// Idle workers spin briefly on atomics (with a pause instruction) before they block on a
// condition variable, so loops issued in quick succession (one per decision step) hand off in
// about a microsecond instead of paying for waking sleeping threads.
//
// Thread-safety contract:
//  - ParallelFor is called from one thread at a time. Calls from several threads are
//    serialized (one loop runs at a time), but a pool is meant to have a single owner.
//  - Jobs of one loop run concurrently and must only write their own outputs (e.g. element
//    `index` of a result vector) or state owned by their `worker` id; anything else they share
//    must be read-only or synchronized by the caller.
//  - Everything the caller wrote before ParallelFor is visible to the jobs, and everything the
//    jobs wrote is visible to the caller after ParallelFor returns.
//  - size() may be called from any thread, jobs included. The destructor must not run while
//    a ParallelFor is running.
class ThreadPool {
 public:
  // Starts a pool of `threads` threads including the calling thread, i.e. threads - 1
  // persistent workers. `threads` of 0 or less means one thread per hardware thread.
  explicit ThreadPool(int threads);

  // Stops the workers and waits for them to exit.
  ~ThreadPool();

  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Returns the number of threads, the calling thread included (at least 1).
  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs job(index, worker) once for every index in [0, n) and returns when all have finished;
  // n <= 0 runs nothing. Indices are handed out in increasing order to whichever thread is
  // free, so the index-to-worker assignment varies between calls: results must not depend on
  // which worker ran a job. `worker` is in [0, size()) and identifies the thread running the job
  // (the calling thread is worker 0); no two jobs with the same `worker` run at the same time, so
  // callers can keep per-worker state (an Env, a policy) in a vector of size() entries.
  //
  // If jobs throw, ParallelFor waits for the running jobs to finish and rethrows the exception
  // of the lowest throwing index, as a sequential loop would: every index below it has run,
  // indices above it may have been skipped. The pool stays usable.
  //
  // A ParallelFor called from inside a job of the same pool runs its loop inline on the
  // calling thread (in index order) instead of deadlocking. The inner jobs get the outer
  // job's worker id, so they run while the outer job is still using that worker's state.
  void ParallelFor(int n, const std::function<void(int index, int worker)>& job);

 private:
  // the body of worker thread `worker` (1 .. size() - 1)
  void WorkerLoop(int worker);
  // claims and runs indices of the current loop until none are left
  void RunJobs(int worker);
  // keeps `error` if `index` is the lowest throwing index so far
  void RecordError(int index, std::exception_ptr error);
  // tells the workers to exit and joins them
  void Stop();

  std::vector<std::thread> workers_;
  // serializes ParallelFor calls
  std::mutex call_mutex_;

  // the current loop, written by the caller before it bumps generation_
  const std::function<void(int, int)>* job_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};    // next index to claim
  std::atomic<int> cancel_{0};  // indices above this are skipped (the lowest throwing index)

  // hand-off: spin briefly on the atomics, then block on the condition variables
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  std::atomic<uint64_t> generation_{0};  // bumped once per loop
  std::atomic<int> pending_{0};          // workers that have not finished the current loop
  std::atomic<bool> stop_{false};

  // the exception of the lowest throwing index of the current loop
  std::mutex error_mutex_;
  int error_index_ = 0;
  std::exception_ptr error_;
};

}  // namespace hrc

#endif  // HRC_BASE_THREAD_POOL_H_
