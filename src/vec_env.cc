#include "hrc/vec_env.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace hrc {

VecEnv::VecEnv(const Config& config, int num_envs, int threads, uint64_t seed)
    : config_(config), seed_(seed) {
  if (num_envs < 1) throw std::invalid_argument("VecEnv: --envs must be at least 1");
  auto cell = CellModel::Load(config.env.mjcf);
  auto planner = std::make_shared<const Planner>(cell, config.robot);
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<Env>(cell, planner, config));
  episode_.assign(num_envs, 0);
  history_.assign(num_envs, {});
  finished_.assign(num_envs, {});
  fault_count_.assign(num_envs, 0);
  obs_.assign(num_envs * kObsDim, 0);
  final_obs_.assign(num_envs * kObsDim, 0);
  reward_.assign(num_envs, 0);
  mask_.assign(num_envs * kNumActions, 0);
  terminated_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
  threads = std::clamp(threads, 1, num_envs);
  errors_.assign(threads, nullptr);
  for (int t = 1; t < threads; ++t) workers_.emplace_back(&VecEnv::Worker, this, t);
}

VecEnv::~VecEnv() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  start_cv_.notify_all();
  for (std::thread& w : workers_) w.join();
}

void VecEnv::RunRange(int t) {
  const int n = num_envs(), threads = this->threads();
  const int begin = n * t / threads, end = n * (t + 1) / threads;
  try {
    for (int i = begin; i < end; ++i) (this->*job_)(i);
  } catch (...) {
    errors_[t] = std::current_exception();
  }
}

namespace {

// polls `ready` for a short while before the caller blocks: a decision step takes about a
// millisecond, and waking a blocked thread can cost as much on a virtual machine
template <typename Ready>
bool Spin(const Ready& ready) {
  for (int k = 0; k < 20000; ++k) {
    if (ready()) return true;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  return ready();
}

}  // namespace

void VecEnv::Worker(int t) {
  uint64_t seen = 0;
  while (true) {
    auto ready = [&] { return stop_.load() || generation_.load() != seen; };
    if (!Spin(ready)) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, ready);
    }
    if (stop_.load()) return;
    seen = generation_.load();
    RunRange(t);
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

void VecEnv::RunParallel(void (VecEnv::*job)(int)) {
  job_ = job;
  pending_.store(static_cast<int>(workers_.size()));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    generation_.fetch_add(1);
  }
  start_cv_.notify_all();
  RunRange(0);
  auto done = [&] { return pending_.load() == 0; };
  if (!Spin(done)) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, done);
  }
  for (std::exception_ptr& e : errors_) {
    if (e) {
      std::exception_ptr first = e;
      std::fill(errors_.begin(), errors_.end(), nullptr);
      std::rethrow_exception(first);
    }
  }
}

void VecEnv::ResetOne(int i) {
  const uint64_t n = envs_.size();
  ResetResult r = envs_[i]->Reset(seed_ + i + n * episode_[i]);
  std::copy(r.obs.begin(), r.obs.end(), obs_.begin() + i * kObsDim);
  std::copy(r.action_mask.begin(), r.action_mask.end(), mask_.begin() + i * kNumActions);
  history_[i].clear();
}

void VecEnv::StepOne(int i, int action) {
  StepResult r = envs_[i]->Step(action);
  history_[i].push_back(action);
  reward_[i] = static_cast<float>(r.reward);
  terminated_[i] = r.terminated;
  truncated_[i] = r.truncated;
  if (r.terminated || r.truncated) {
    std::copy(r.obs.begin(), r.obs.end(), final_obs_.begin() + i * kObsDim);
    finished_[i].push_back(envs_[i]->stats());
    fault_count_[i] += r.info.physics_fault;
    ++episode_[i];
    ResetOne(i);
  } else {
    std::copy(r.obs.begin(), r.obs.end(), obs_.begin() + i * kObsDim);
    std::copy(r.action_mask.begin(), r.action_mask.end(), mask_.begin() + i * kNumActions);
  }
}

void VecEnv::StepWithAction(int i) { StepOne(i, actions_[i]); }

void VecEnv::Reset() {
  std::fill(reward_.begin(), reward_.end(), 0.f);
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  RunParallel(&VecEnv::ResetOne);
}

void VecEnv::Step(const int* actions) {
  actions_ = actions;
  RunParallel(&VecEnv::StepWithAction);
  int faults = 0;
  for (int f : fault_count_) faults += f;
  if (faults > physics_faults_) {
    std::fprintf(stderr, "warning: %d physics fault(s): episode reset (total %d)\n",
                 faults - physics_faults_, faults);
    physics_faults_ = faults;
  }
}

std::vector<EpisodeStats> VecEnv::TakeFinished() {
  std::vector<EpisodeStats> out;
  for (auto& f : finished_) {
    out.insert(out.end(), f.begin(), f.end());
    f.clear();
  }
  return out;
}

std::vector<std::vector<int64_t>> VecEnv::SaveState() const {
  std::vector<std::vector<int64_t>> state;
  for (int i = 0; i < num_envs(); ++i) {
    std::vector<int64_t> s = {static_cast<int64_t>(episode_[i])};
    s.insert(s.end(), history_[i].begin(), history_[i].end());
    state.push_back(std::move(s));
  }
  return state;
}

void VecEnv::LoadState(const std::vector<std::vector<int64_t>>& state) {
  if (static_cast<int>(state.size()) != num_envs()) {
    throw std::invalid_argument("environment state is for " + std::to_string(state.size()) +
                                " environments, this run has " + std::to_string(num_envs()));
  }
  // replay each environment's current episode: the twin is deterministic for a seed and actions
  for (int i = 0; i < num_envs(); ++i) {
    episode_[i] = state[i].at(0);
    ResetOne(i);
    for (size_t k = 1; k < state[i].size(); ++k) StepOne(i, static_cast<int>(state[i][k]));
  }
  TakeFinished();
}

}  // namespace hrc
