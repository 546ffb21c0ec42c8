#include "hrc/env/vec_env.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "hrc/base/byte_io.h"

namespace hrc {

VecEnv::VecEnv(const Config& config, int num_envs, int threads, uint64_t seed, int first_env,
               int total_envs)
    : config_(config),
      seed_(seed),
      first_env_(first_env),
      total_envs_(total_envs > 0 ? total_envs : num_envs),
      pool_(std::max(1, std::min(threads, num_envs))) {
  if (num_envs < 1) throw std::invalid_argument("VecEnv: --envs must be at least 1");
  if (first_env < 0 || first_env + num_envs > total_envs_) {
    throw std::invalid_argument("VecEnv: environments outside the pool of all ranks");
  }
  auto cell = CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const Planner>(cell, config.robot);
  for (int i = 0; i < num_envs; ++i) envs_.push_back(std::make_unique<Env>(cell, planner, config));
  episode_.assign(num_envs, 0);
  finished_.assign(num_envs, {});
  fault_count_.assign(num_envs, 0);
  policy_obs_dim_ = obs_dim_ = envs_[0]->obs_dim();
  num_actions_ = envs_[0]->num_actions();
  obs_.assign(num_envs * obs_dim_, 0);
  final_obs_.assign(num_envs * obs_dim_, 0);
  reward_.assign(num_envs, 0);
  mask_.assign(num_envs * num_actions_, 0);
  terminated_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
}

VecEnv::~VecEnv() = default;

void VecEnv::SetTruthShare(double share) {
  for (auto& env : envs_) env->set_truth_share(share);
}

void VecEnv::SetOracleFields(bool on) {
  oracle_fields_ = on;
  obs_dim_ = policy_obs_dim_ + (on ? ObsDim(envs_[0]->cell(), PerceptionMode::kOracle) : 0);
  obs_.assign(num_envs() * obs_dim_, 0);
  final_obs_.assign(num_envs() * obs_dim_, 0);
}

void VecEnv::WriteRow(int i, const Observation& obs, std::vector<float>* rows) const {
  float* row = rows->data() + size_t(i) * obs_dim_;
  std::copy(obs.begin(), obs.end(), row);
  if (oracle_fields_) envs_[i]->ObserveOracle(row + policy_obs_dim_);
}

void VecEnv::ResetOne(int i) {
  const uint64_t seed = seed_ + (first_env_ + i) + uint64_t(total_envs_) * episode_[i];
  ResetResult r = envs_[i]->Reset(seed);
  if (!teachers_.empty()) teachers_[i]->Reset(seed);
  WriteRow(i, r.obs, &obs_);
  std::copy(r.action_mask.begin(), r.action_mask.begin() + num_actions_,
            mask_.begin() + i * num_actions_);
}

void VecEnv::StepOne(int i, int action) {
  StepResult r = envs_[i]->Step(action);
  reward_[i] = static_cast<float>(r.reward);
  terminated_[i] = r.terminated;
  truncated_[i] = r.truncated;
  if (r.terminated || r.truncated) {
    WriteRow(i, r.obs, &final_obs_);
    finished_[i].push_back(envs_[i]->stats());
    fault_count_[i] += r.info.physics_fault;
    ++episode_[i];
    ResetOne(i);
  } else {
    WriteRow(i, r.obs, &obs_);
    std::copy(r.action_mask.begin(), r.action_mask.begin() + num_actions_,
              mask_.begin() + i * num_actions_);
  }
}

void VecEnv::Reset() {
  std::fill(reward_.begin(), reward_.end(), 0.f);
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  pool_.ParallelFor(num_envs(), [this](int i, int) { ResetOne(i); });
}

void VecEnv::Step(const int* actions) {
  // each job steps its own environment and writes only that environment's rows
  pool_.ParallelFor(num_envs(), [this, actions](int i, int) { StepOne(i, actions[i]); });
  ReportFaults();
}

void VecEnv::Run(int steps, RowActor* actor) {
  pool_.ParallelFor(num_envs(), [this, steps, actor](int i, int) {
    float* obs = obs_.data() + i * obs_dim_;
    uint8_t* mask = mask_.data() + i * num_actions_;
    for (int t = 0; t < steps; ++t) {
      if (!teachers_.empty()) {
        teacher_[i] = teachers_[i]->Act(*envs_[i], envs_[i]->Observe(), envs_[i]->action_mask());
      }
      StepOne(i, actor->Act(i, t, obs, mask));
      const bool ended = terminated_[i] || truncated_[i];
      actor->Observe(i, t, reward_[i], terminated_[i], truncated_[i],
                     ended ? final_obs_.data() + i * obs_dim_ : nullptr);
    }
  });
  ReportFaults();
}

void VecEnv::SetTeacher(const PolicyFactory& make) {
  teachers_.clear();
  teacher_.assign(num_envs(), -1);
  if (!make) return;
  for (int i = 0; i < num_envs(); ++i) {
    teachers_.push_back(make());
    // the episode under way
    teachers_.back()->Reset(seed_ + (first_env_ + i) + uint64_t(total_envs_) * episode_[i]);
  }
}

void VecEnv::ReportFaults() {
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

std::vector<std::string> VecEnv::SaveState() const {
  std::vector<std::string> state;
  for (int i = 0; i < num_envs(); ++i) {
    ByteWriter w;
    w.Put(episode_[i]);
    std::string bytes = w.bytes() + EnvStateToBytes(envs_[i]->Snapshot());
    state.push_back(std::move(bytes));
  }
  return state;
}

void VecEnv::LoadState(const std::vector<std::string>& state) {
  if (static_cast<int>(state.size()) != num_envs()) {
    throw std::invalid_argument("environment state is for " + std::to_string(state.size()) +
                                " environments, this run has " + std::to_string(num_envs()));
  }
  // restore each environment's snapshot: the same present, hence the same future
  for (int i = 0; i < num_envs(); ++i) {
    if (state[i].size() < sizeof(uint64_t)) {
      throw std::invalid_argument("environment state " + std::to_string(i) + " is truncated");
    }
    std::memcpy(&episode_[i], state[i].data(), sizeof(uint64_t));
    envs_[i]->Restore(
        EnvStateFromBytes(envs_[i]->twin().model(), state[i].substr(sizeof(uint64_t))));
    if (envs_[i]->done()) {
      throw std::invalid_argument("environment state " + std::to_string(i) +
                                  " holds an ended episode");
    }
    const ActionMask mask = envs_[i]->action_mask();
    WriteRow(i, envs_[i]->Observe(), &obs_);
    std::copy(mask.begin(), mask.begin() + num_actions_, mask_.begin() + i * num_actions_);
  }
  std::fill(reward_.begin(), reward_.end(), 0.f);
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  TakeFinished();
}

}  // namespace hrc
