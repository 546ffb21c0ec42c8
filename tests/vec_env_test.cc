#include "hrc/env/vec_env.h"

#include <gtest/gtest.h>

#include "hrc/env/observation.h"
#include "hrc/env/policy.h"
#include "test_util.h"

namespace hrc {
namespace {

const int kOracleDim = ObsDim(PerceptionMode::kOracle);

// the first valid action in index order: deterministic and cheap
std::vector<int> FirstValid(const BatchEnv& env) {
  std::vector<int> a(env.num_envs());
  for (int i = 0; i < env.num_envs(); ++i) {
    const uint8_t* m = env.action_mask() + i * kNumActions;
    a[i] = static_cast<int>(std::find(m, m + kNumActions, 1) - m);
  }
  return a;
}

class VecEnvTest : public hrc_test::MujocoTest {};

TEST_F(VecEnvTest, MatchesSingleEnvironmentsAndAutoResets) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=3"});
  VecEnv vec(c, 3, 2, 100);
  vec.Reset();
  std::vector<std::unique_ptr<Env>> single;
  for (int i = 0; i < 3; ++i) {
    single.push_back(std::make_unique<Env>(hrc_test::Cell(), hrc_test::DefaultPlanner(), c));
    single[i]->Reset(100 + i);
  }
  int episodes_ended = 0;
  int episode[3] = {0, 0, 0};
  for (int step = 0; step < 60; ++step) {
    std::vector<int> a = FirstValid(vec);
    vec.Step(a.data());
    for (int i = 0; i < 3; ++i) {
      StepResult r = single[i]->Step(a[i]);
      ASSERT_EQ(vec.reward()[i], static_cast<float>(r.reward));
      ASSERT_EQ(vec.truncated()[i], r.truncated);
      if (r.terminated || r.truncated) {
        ++episodes_ended;
        // the final observation is kept; episode k of env i uses seed 100 + i + 3 k
        ASSERT_EQ(std::vector<float>(vec.final_obs() + i * kOracleDim,
                                     vec.final_obs() + (i + 1) * kOracleDim),
                  std::vector<float>(r.obs.begin(), r.obs.end()));
        single[i]->Reset(100 + i + 3 * ++episode[i]);
      } else {
        for (int k = 0; k < kOracleDim; ++k) {
          ASSERT_EQ(vec.obs()[i * kOracleDim + k], r.obs[k])
              << "env " << i << " step " << step << " obs[" << k << "]";
        }
      }
    }
  }
  EXPECT_GT(episodes_ended, 0);
  EXPECT_EQ(static_cast<int>(vec.TakeFinished().size()), episodes_ended);
}

TEST_F(VecEnvTest, SaveAndLoadStateReplaysExactly) {
  Config c = hrc_test::MakeConfig();
  VecEnv a(c, 2, 2, 5), b(c, 2, 1, 5);
  a.Reset();
  for (int step = 0; step < 25; ++step) {
    std::vector<int> act = FirstValid(a);
    a.Step(act.data());
  }
  b.LoadState(a.SaveState());
  EXPECT_EQ(std::vector<float>(a.obs(), a.obs() + 2 * kOracleDim),
            std::vector<float>(b.obs(), b.obs() + 2 * kOracleDim));
  std::vector<int> act = FirstValid(a);
  a.Step(act.data());
  b.Step(act.data());
  EXPECT_EQ(a.reward()[0], b.reward()[0]);
  EXPECT_EQ(a.reward()[1], b.reward()[1]);
}

TEST_F(VecEnvTest, TruthShareReachesEveryEnvironmentsNextEpisodes) {
  // the curriculum's share: 1 makes every row's zone posterior the true target (one-hot), 0 the
  // goal filter's prior at the desk (spread over the zones a task may start at)
  const Config c = hrc_test::MakeConfig({"perception.mode=tracked"});
  const int offset = FieldOffset(PerceptionMode::kTracked, "zone_posterior");
  auto one_hot_rows = [&](VecEnv& vec) {
    int n = 0;
    for (int i = 0; i < vec.num_envs(); ++i) {
      const float* p = vec.obs() + i * vec.obs_dim() + offset;
      int ones = 0, minus_ones = 0;
      for (int z = 0; z < kNumHumanZones; ++z) ones += p[z] == 1, minus_ones += p[z] == -1;
      n += ones == 1 && minus_ones == kNumHumanZones - 1;
    }
    return n;
  };
  VecEnv vec(c, 4, 2, 7);
  vec.Reset();
  EXPECT_EQ(one_hot_rows(vec), 0);
  vec.SetTruthShare(1);
  vec.Reset();
  EXPECT_EQ(one_hot_rows(vec), 4);
  vec.SetTruthShare(0);
  vec.Reset();
  EXPECT_EQ(one_hot_rows(vec), 0);
}

TEST_F(VecEnvTest, InvalidActionSurfacesAsException) {
  VecEnv vec(hrc_test::MakeConfig(), 2, 2, 0);
  vec.Reset();
  int bad[2] = {kCrateOut, kCrateOut};
  EXPECT_THROW(vec.Step(bad), std::invalid_argument);
}

}  // namespace
}  // namespace hrc
