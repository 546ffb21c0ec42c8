// Generalized advantage estimation over a rollout of T steps x N environments (torch-free).
#ifndef HRC_LEARNER_GAE_H_
#define HRC_LEARNER_GAE_H_

#include <cstdint>

namespace hrc {

// Computes advantages and returns (= advantages + values) as sb3's RolloutBuffer does. Arrays are
// [T][N] row-major. episode_starts[t][i] is 1 if observation t of env i began an episode;
// last_values are V(obs after the last step) and last_dones whether the last step ended an
// episode. A truncated episode must have had gamma * V(final obs) added to its last reward
// (see AddTruncationBootstrap); a terminated one bootstraps nothing.
void ComputeGae(const float* rewards, const float* values, const uint8_t* episode_starts,
                const float* last_values, const uint8_t* last_dones, int T, int N, double gamma,
                double gae_lambda, float* advantages, float* returns);

// Adds gamma * final_values[i] to rewards[i] where truncated[i] and not terminated[i].
void AddTruncationBootstrap(float* rewards, const uint8_t* terminated, const uint8_t* truncated,
                            const float* final_values, int N, double gamma);

}  // namespace hrc

#endif  // HRC_LEARNER_GAE_H_
