// The episode loop, written once: reset, then act and step until the episode ends, with a hook
// that sees every step and may stop early (docs/DESIGN.md#the-decision-process).
#ifndef HRC_ENV_EPISODE_H_
#define HRC_ENV_EPISODE_H_

#include <cstdint>
#include <functional>

#include "hrc/env/env.h"
#include "hrc/env/policy.h"

namespace hrc {

// One decision of an episode, as the per-step hook sees it.
struct EpisodeStep {
  int index = 0;                       // the decision's number in the episode, from 0
  int action = -1;                     // the action taken
  const StepResult* result = nullptr;  // what Env::Step returned (the next decision's obs, mask)
};

// Picks the action of one decision from the environment, its observation and validity mask (the
// signature of Policy::Act).
using ActFn = std::function<int(const Env& env, const Observation& obs, const ActionMask& mask)>;

// Called after every step with what it did; returns true to go on, false to end the run there.
using StepHook = std::function<bool(const EpisodeStep& step)>;

// What one run of the episode loop did.
struct EpisodeRun {
  EpisodeStats stats;  // the environment's statistics where the run ended
  int steps = 0;       // decisions stepped
  double reward = 0;   // the sum of the steps' rewards, in step order
  bool done = false;   // the episode ended (Env::done); false: the hook stopped it first
};

// Runs the episode of `seed` on `env`: resets the environment, then, until the episode ends,
// asks `act` for an action with the current observation and mask, steps the environment with
// it and calls `hook` (if set) with the step, stopping when the hook returns false. `act` is
// called before every step and `hook` after it, each exactly once per decision, so either may
// inspect `env` there. Only `env` is reset: a policy behind `act` is the caller's to reset.
// Not thread-safe on one `env`; runs on distinct environments may run on different threads
// (the environments may share their cell model and planner).
EpisodeRun RunEpisode(Env* env, const ActFn& act, uint64_t seed, const StepHook& hook = {});

// The same with `policy` acting: it is reset with `seed` before the environment is. Not
// thread-safe on one `env` or `policy` (a policy serves one environment at a time).
EpisodeRun RunEpisode(Env* env, Policy* policy, uint64_t seed, const StepHook& hook = {});

}  // namespace hrc

#endif  // HRC_ENV_EPISODE_H_
