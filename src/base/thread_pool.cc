#include "hrc/base/thread_pool.h"

#include <algorithm>
#include <climits>
#include <utility>

namespace hrc {
namespace {

// the pool whose job the current thread is running (nullptr outside jobs) and its worker id
thread_local const ThreadPool* current_pool = nullptr;
thread_local int current_worker = 0;

// marks the calling thread as `worker` of `pool` while it runs jobs of a loop
class CurrentPoolScope {
 public:
  CurrentPoolScope(const ThreadPool* pool, int worker)
      : pool_(current_pool), worker_(current_worker) {
    current_pool = pool;
    current_worker = worker;
  }
  ~CurrentPoolScope() {
    current_pool = pool_;
    current_worker = worker_;
  }
  CurrentPoolScope(const CurrentPoolScope&) = delete;
  CurrentPoolScope& operator=(const CurrentPoolScope&) = delete;

 private:
  const ThreadPool* pool_;
  int worker_;
};

// polls `ready` for a short while (well under a millisecond) before the caller blocks: a
// decision step takes about a millisecond, and waking a blocked thread can cost as much on a
// virtual machine. Yielding now and then lets a thread that has work run on this core when
// there are more threads than cores (otherwise spinning threads starve it for a time slice).
template <typename Ready>
bool Spin(const Ready& ready) {
  for (int k = 1; k <= 20000; ++k) {
    if (ready()) return true;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    asm volatile("yield");
#endif
    if (k % 64 == 0) std::this_thread::yield();
  }
  return ready();
}

}  // namespace

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  workers_.reserve(threads - 1);
  try {
    for (int w = 1; w < threads; ++w) workers_.emplace_back(&ThreadPool::WorkerLoop, this, w);
  } catch (...) {
    // a thread could not be started: join the ones that were
    Stop();
    throw;
  }
}

ThreadPool::~ThreadPool() { Stop(); }

void ThreadPool::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  start_cv_.notify_all();
  for (std::thread& w : workers_) w.join();
  workers_.clear();
}

void ThreadPool::WorkerLoop(int worker) {
  current_pool = this;
  current_worker = worker;
  uint64_t seen = 0;
  while (true) {
    // wait for the next loop (or the end of the pool)
    auto ready = [&] { return stop_.load() || generation_.load() != seen; };
    if (!Spin(ready)) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, ready);
    }
    if (stop_.load()) return;
    seen = generation_.load();
    RunJobs(worker);
    // the last worker to finish wakes the caller
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

void ThreadPool::RunJobs(int worker) {
  const std::function<void(int, int)>& job = *job_;
  while (true) {
    // indices are claimed in increasing order, so every index below a claimed one is taken
    const int i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= n_ || i > cancel_.load(std::memory_order_relaxed)) return;
    try {
      job(i, worker);
    } catch (...) {
      RecordError(i, std::current_exception());
    }
  }
}

void ThreadPool::RecordError(int index, std::exception_ptr error) {
  std::lock_guard<std::mutex> lock(error_mutex_);
  if (index < error_index_) {
    error_index_ = index;
    error_ = std::move(error);
    cancel_.store(index, std::memory_order_relaxed);
  }
}

void ThreadPool::ParallelFor(int n, const std::function<void(int index, int worker)>& job) {
  if (n <= 0) return;

  // nested calls, single-threaded pools and single jobs run inline, in index order
  if (current_pool == this || workers_.empty() || n == 1) {
    const int worker = current_pool == this ? current_worker : 0;
    CurrentPoolScope scope(this, worker);
    for (int i = 0; i < n; ++i) job(i, worker);
    return;
  }

  std::lock_guard<std::mutex> call(call_mutex_);
  job_ = &job;
  n_ = n;
  next_.store(0);
  cancel_.store(INT_MAX);
  error_index_ = INT_MAX;
  error_ = nullptr;
  pending_.store(static_cast<int>(workers_.size()));

  // publish the loop; the lock makes sure no blocked worker misses the notification
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation_.fetch_add(1);
  }
  start_cv_.notify_all();

  // the calling thread works as worker 0
  {
    CurrentPoolScope scope(this, 0);
    RunJobs(0);
  }

  // wait for the workers: spin first, then block
  auto done = [&] { return pending_.load() == 0; };
  if (!Spin(done)) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, done);
  }
  job_ = nullptr;

  // rethrow the exception of the lowest throwing index
  if (error_) {
    std::exception_ptr error = std::move(error_);
    error_ = nullptr;
    std::rethrow_exception(error);
  }
}

}  // namespace hrc
