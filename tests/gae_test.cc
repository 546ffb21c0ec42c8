#include "hrc/learner/gae.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

TEST(GaeTest, HandComputedSequenceWithTerminationAndTruncation) {
  // one env, 4 steps, gamma 0.9, lambda 0.5. Step 1 terminates (step 2 starts a new episode);
  // step 3 is truncated: its reward already carries gamma * V(final obs) = 0.9 * 2 = 1.8.
  const float rewards[4] = {1, 2, 0.5f, 1 + 1.8f};
  const float values[4] = {0.5f, 1.0f, 0.2f, 0.4f};
  const uint8_t starts[4] = {1, 0, 1, 0};
  const float last_values[1] = {3.0f};  // V of the next episode's first obs: not used
  const uint8_t last_dones[1] = {1};
  float adv[4], ret[4];
  ComputeGae(rewards, values, starts, last_values, last_dones, 4, 1, 0.9, 0.5, adv, ret);
  // t=3: delta = 2.8 - 0.4 = 2.4 (done: no bootstrap from last_values)
  EXPECT_NEAR(adv[3], 2.4, 1e-6);
  // t=2: delta = 0.5 + 0.9 * 0.4 - 0.2 = 0.66; gae = 0.66 + 0.45 * 2.4 = 1.74
  EXPECT_NEAR(adv[2], 1.74, 1e-6);
  // t=1: next obs starts an episode: delta = 2 - 1 = 1; gae = 1
  EXPECT_NEAR(adv[1], 1.0, 1e-6);
  // t=0: delta = 1 + 0.9 * 1 - 0.5 = 1.4; gae = 1.4 + 0.45 * 1 = 1.85
  EXPECT_NEAR(adv[0], 1.85, 1e-6);
  for (int t = 0; t < 4; ++t) EXPECT_NEAR(ret[t], adv[t] + values[t], 1e-6);
}

TEST(GaeTest, BootstrapsFromLastValuesWhenRolloutEndsMidEpisode) {
  const float rewards[2] = {1, 1};
  const float values[2] = {0, 0};
  const uint8_t starts[2] = {0, 0};
  const float last_values[1] = {10};
  const uint8_t last_dones[1] = {0};
  float adv[2], ret[2];
  ComputeGae(rewards, values, starts, last_values, last_dones, 2, 1, 0.5, 1.0, adv, ret);
  EXPECT_NEAR(adv[1], 1 + 0.5 * 10, 1e-6);
  EXPECT_NEAR(adv[0], 1 + 0.5 * 6, 1e-6);
}

TEST(GaeTest, EnvironmentsAreIndependentColumns) {
  // [T=2][N=2]: env 0 terminates at t=0, env 1 does not
  const float rewards[4] = {1, 2, 3, 4};
  const float values[4] = {0, 0, 0, 0};
  const uint8_t starts[4] = {1, 1, 1, 0};
  const float last_values[2] = {0, 1};
  const uint8_t last_dones[2] = {0, 0};
  float adv[4], ret[4];
  ComputeGae(rewards, values, starts, last_values, last_dones, 2, 2, 1.0, 1.0, adv, ret);
  EXPECT_NEAR(adv[0], 1, 1e-6);      // env 0, t=0: next obs starts an episode
  EXPECT_NEAR(adv[2], 3, 1e-6);      // env 0, t=1
  EXPECT_NEAR(adv[3], 4 + 1, 1e-6);  // env 1, t=1
  EXPECT_NEAR(adv[1], 2 + 5, 1e-6);  // env 1, t=0
}

TEST(GaeTest, TruncationBootstrapOnlyForTruncated) {
  float rewards[3] = {1, 1, 1};
  const uint8_t terminated[3] = {1, 0, 0};
  const uint8_t truncated[3] = {0, 1, 0};
  const float final_values[3] = {5, 5, 5};
  AddTruncationBootstrap(rewards, terminated, truncated, final_values, 3, 0.9);
  EXPECT_FLOAT_EQ(rewards[0], 1);
  EXPECT_FLOAT_EQ(rewards[1], 1 + 4.5f);
  EXPECT_FLOAT_EQ(rewards[2], 1);
}

}  // namespace
}  // namespace hrc
