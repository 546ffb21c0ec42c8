// The batched-array interface the learner sees: N environments stepped together.
#ifndef HRC_ENV_BATCH_ENV_H_
#define HRC_ENV_BATCH_ENV_H_

#include <cstdint>
#include <string>
#include <vector>

namespace hrc {

// Acts in one environment at a time while BatchEnv::Run steps them. Thread-safety contract:
// called from the environments' worker threads, concurrently for different environments but
// never twice at once for the same one; an answer must depend only on that environment's own
// history (its rows and its own state), so that results do not depend on the thread count.
class RowActor {
 public:
  virtual ~RowActor() = default;
  // Returns the action of step `t` of environment `env` (valid under `mask`).
  virtual int Act(int env, int t, const float* obs, const uint8_t* mask) = 0;
  // Receives the outcome of that step. `final_obs` is the ended episode's last observation when
  // `terminated` or `truncated` (the environment has then been reset), else null.
  virtual void Observe(int env, int t, float reward, bool terminated, bool truncated,
                       const float* final_obs) = 0;
};

// N environments with preallocated batch buffers. After Reset or Step, the buffers hold, per
// environment i: obs[i * obs_dim ...], action_mask[i * num_actions ...] (valid actions), reward[i],
// terminated[i], truncated[i]; where an episode ended, the environment was reset (obs holds the
// new episode's first observation) and final_obs holds the last observation of the ended one.
// Called only from the learner thread.
class BatchEnv {
 public:
  virtual ~BatchEnv() = default;
  virtual int num_envs() const = 0;
  virtual int obs_dim() const = 0;
  virtual int num_actions() const = 0;

  // Starts every environment's first episode.
  virtual void Reset() = 0;
  // Steps environment i with actions[i] (valid under its mask), auto-resetting ended episodes.
  virtual void Step(const int* actions) = 0;

  virtual const float* obs() const = 0;
  virtual const uint8_t* action_mask() const = 0;
  virtual const float* reward() const = 0;
  virtual const uint8_t* terminated() const = 0;
  virtual const uint8_t* truncated() const = 0;
  virtual const float* final_obs() const = 0;
  // The teacher's action for environment i's current observation, where the environments have
  // a teacher (imitation learning; written in Run just before the actor is asked for
  // environment i, so an actor may read its own environment's entry); null otherwise.
  virtual const int* teacher_action() const { return nullptr; }

  // Runs `steps` steps of every environment with the actions of `actor`. This default steps the
  // environments together, step by step; an implementation may instead run each environment's
  // steps as one job of its own (VecEnv does), since the actor answers per environment. After
  // it, the buffers hold the state after the last step.
  virtual void Run(int steps, RowActor* actor) {
    const int n = num_envs(), d = obs_dim(), a = num_actions();
    std::vector<int> actions(n);
    for (int t = 0; t < steps; ++t) {
      for (int i = 0; i < n; ++i)
        actions[i] = actor->Act(i, t, obs() + i * d, action_mask() + i * a);
      Step(actions.data());
      for (int i = 0; i < n; ++i) {
        const bool ended = terminated()[i] || truncated()[i];
        actor->Observe(i, t, reward()[i], terminated()[i], truncated()[i],
                       ended ? final_obs() + i * d : nullptr);
      }
    }
  }

  // Returns what restores the environments exactly: one byte string per environment (e.g. its
  // episode index and state snapshot); LoadState puts the environments back into that state
  // (throws std::invalid_argument for a state of another shape or build).
  virtual std::vector<std::string> SaveState() const = 0;
  virtual void LoadState(const std::vector<std::string>& state) = 0;
};

}  // namespace hrc

#endif  // HRC_ENV_BATCH_ENV_H_
