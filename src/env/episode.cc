#include "hrc/env/episode.h"

#include <utility>

namespace hrc {

EpisodeRun RunEpisode(Env* env, const ActFn& act, uint64_t seed, const StepHook& hook) {
  ResetResult reset = env->Reset(seed);
  Observation obs = std::move(reset.obs);
  ActionMask mask = reset.action_mask;
  EpisodeRun run;
  bool go_on = true;
  while (go_on && !env->done()) {
    const int action = act(*env, obs, mask);
    StepResult result = env->Step(action);
    run.reward += result.reward;
    if (hook) go_on = hook(EpisodeStep{run.steps, action, &result});
    ++run.steps;
    obs = std::move(result.obs);
    mask = result.action_mask;
  }
  run.stats = env->stats();
  run.done = env->done();
  return run;
}

EpisodeRun RunEpisode(Env* env, Policy* policy, uint64_t seed, const StepHook& hook) {
  policy->Reset(seed);
  return RunEpisode(
      env,
      [policy](const Env& e, const Observation& obs, const ActionMask& mask) {
        return policy->Act(e, obs, mask);
      },
      seed, hook);
}

}  // namespace hrc
