#include "hrc/learner/gae.h"

namespace hrc {

void ComputeGae(const float* rewards, const float* values, const uint8_t* episode_starts,
                const float* last_values, const uint8_t* last_dones, int T, int N, double gamma,
                double gae_lambda, float* advantages, float* returns) {
  for (int i = 0; i < N; ++i) {
    double last_gae = 0;
    for (int t = T - 1; t >= 0; --t) {
      double next_non_terminal, next_value;
      if (t == T - 1) {
        next_non_terminal = 1.0 - last_dones[i];
        next_value = last_values[i];
      } else {
        next_non_terminal = 1.0 - episode_starts[(t + 1) * N + i];
        next_value = values[(t + 1) * N + i];
      }
      const int k = t * N + i;
      double delta = rewards[k] + gamma * next_value * next_non_terminal - values[k];
      last_gae = delta + gamma * gae_lambda * next_non_terminal * last_gae;
      advantages[k] = static_cast<float>(last_gae);
      returns[k] = static_cast<float>(last_gae + values[k]);
    }
  }
}

void AddTruncationBootstrap(float* rewards, const uint8_t* terminated, const uint8_t* truncated,
                            const float* final_values, int N, double gamma) {
  for (int i = 0; i < N; ++i) {
    if (truncated[i] && !terminated[i]) rewards[i] += static_cast<float>(gamma * final_values[i]);
  }
}

}  // namespace hrc
