// N copies of the scheduling environment stepped by a thread pool into batch buffers.
#ifndef HRC_ENV_VEC_ENV_H_
#define HRC_ENV_VEC_ENV_H_

#include <memory>
#include <string>
#include <vector>

#include "hrc/base/thread_pool.h"
#include "hrc/env/batch_env.h"
#include "hrc/env/env.h"
#include "hrc/env/policy.h"

namespace hrc {

// Environment i runs episodes with seeds seed + (first_env + i) + total_envs * k (k = 0, 1, ...;
// by default first_env 0 and total_envs N: seed + i + N * k): a data-parallel run's ranks hold
// the slices [first_env, first_env + N) of one pool of total_envs environments, so that no two
// ranks share an episode and R ranks of N environments see the episodes of one process of R * N
// (docs/DESIGN.md#training-on-several-machines). Each environment
// owns its Env (mjData and RNG on the shared model); worker threads write straight into the batch
// buffers, each to its own rows, so results are bit-identical whatever the thread count.
// Physics faults end an episode as truncated; they are logged and counted.
class VecEnv : public BatchEnv {
 public:
  VecEnv(const Config& config, int num_envs, int threads, uint64_t seed, int first_env = 0,
         int total_envs = 0);
  ~VecEnv() override;

  // Makes each row the observation followed by the oracle layout's fields (ObsDim(kOracle) more
  // floats in obs() and final_obs()): the input of an asymmetric critic in training
  // (learner.critic_input: oracle); the actor reads the first ObsDim(perception.mode). Call
  // before Reset.
  void SetOracleFields(bool on);

  // Sets every environment's share of episodes with truth fields (Env::set_truth_share; the
  // curriculum of learner.intent_curriculum_steps) for the episodes that start from now on.
  // Called only from the learner thread, between rollouts.
  void SetTruthShare(double share);

  int num_envs() const override { return static_cast<int>(envs_.size()); }
  int obs_dim() const override { return obs_dim_; }
  int num_actions() const override { return num_actions_; }
  // Returns the cell description the environments model.
  const Cell& cell() const { return envs_[0]->cell(); }
  void Reset() override;
  void Step(const int* actions) override;
  // Runs each environment's `steps` steps as one job on the pool (no barrier between steps), so
  // both cores stay busy while the actor works; bit-identical to the default for any threads.
  void Run(int steps, RowActor* actor) override;
  const float* obs() const override { return obs_.data(); }
  const uint8_t* action_mask() const override { return mask_.data(); }
  const float* reward() const override { return reward_.data(); }
  const uint8_t* terminated() const override { return terminated_.data(); }
  const uint8_t* truncated() const override { return truncated_.data(); }
  const float* final_obs() const override { return final_obs_.data(); }
  // Each environment's episode index and EnvState snapshot, as bytes.
  std::vector<std::string> SaveState() const override;
  void LoadState(const std::vector<std::string>& state) override;

  const int* teacher_action() const override {
    return teachers_.empty() ? nullptr : teacher_.data();
  }
  // Gives every environment a teacher made by `make` (reset with each episode's seed), whose
  // action Run writes into teacher_action(); an empty factory removes the teachers.
  void SetTeacher(const PolicyFactory& make);

  // Returns the statistics of episodes that ended since the last call, in environment order.
  std::vector<EpisodeStats> TakeFinished();
  int physics_faults() const { return physics_faults_; }
  int threads() const { return pool_.size(); }

 private:
  void ResetOne(int i);
  void StepOne(int i, int action);
  // writes environment i's row of `rows`: `obs`, then the oracle fields if they are on
  void WriteRow(int i, const Observation& obs, std::vector<float>* rows) const;
  // warns once about physics faults counted since the last report
  void ReportFaults();

  Config config_;
  int obs_dim_ = 0, policy_obs_dim_ = 0;  // a row; the policy's observation at its start
  int num_actions_ = 0;                   // the cell's
  bool oracle_fields_ = false;
  uint64_t seed_;
  int first_env_ = 0, total_envs_ = 0;  // this slice's place in the pool of all ranks' envs
  std::vector<std::unique_ptr<Env>> envs_;
  std::vector<uint64_t> episode_;  // episode index per env
  std::vector<std::vector<EpisodeStats>> finished_;
  std::vector<float> obs_, final_obs_, reward_;
  std::vector<uint8_t> mask_, terminated_, truncated_;
  std::vector<int> fault_count_;
  std::vector<std::unique_ptr<Policy>> teachers_;  // one per environment, or none
  std::vector<int> teacher_;
  int physics_faults_ = 0;

  // steps the environments, one job per environment (declared last: its workers stop first)
  ThreadPool pool_;
};

}  // namespace hrc

#endif  // HRC_ENV_VEC_ENV_H_
