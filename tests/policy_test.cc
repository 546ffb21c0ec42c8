#include "hrc/env/policy.h"

#include <gtest/gtest.h>

#include "hrc/env/episode.h"
#include "test_util.h"

namespace hrc {
namespace {

class PolicyTest : public hrc_test::MujocoTest {
 protected:
  Env env_{hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig()};
};

TEST_F(PolicyTest, RandomPicksOnlyValidActionsAndAllOfThem) {
  RandomPolicy policy;
  policy.Reset(1);
  ResetResult r = env_.Reset(1);
  int count[kMaxActions] = {};
  for (int i = 0; i < 900; ++i) {
    int a = policy.Act(env_, r.obs, r.action_mask);
    ASSERT_TRUE(r.action_mask[a]);
    ++count[a];
  }
  for (int a = 0; a < kNumActions; ++a) {
    if (r.action_mask[a]) {
      EXPECT_GT(count[a], 50) << env_.cell().ActionName(a);
    }
  }
}

TEST_F(PolicyTest, GreedyPicksShortestProductiveAction) {
  GreedyPolicy policy;
  ResetResult r = env_.Reset(2);
  int a = policy.Act(env_, r.obs, r.action_mask);
  double t = env_.twin().PlanFor(a).duration;
  for (int b = 0; b < kNumActions; ++b) {
    if (env_.cell().action(b).productive && r.action_mask[b]) {
      EXPECT_LE(t, env_.twin().PlanFor(b).duration + 1e-12) << env_.cell().ActionName(b);
    }
  }
  EXPECT_TRUE(env_.cell().action(a).productive);
}

TEST_F(PolicyTest, GreedyNeverWaitsWhileWorkIsPossible) {
  GreedyPolicy policy;
  auto act = [&](const Env& env, const Observation& obs, const ActionMask& mask) {
    int a = policy.Act(env, obs, mask);
    const ProcessState& s = env.twin().state();
    const Process& p = env.twin().process();
    if (a == kWait) {
      EXPECT_FALSE(p.AnyProductive(s, kComponentGripper) || p.AnyProductive(s, kCrateGripper));
    }
    if (a == kToolChange) {
      EXPECT_FALSE(p.AnyProductive(s, s.tool()));
    }
    return a;
  };
  EXPECT_TRUE(RunEpisode(&env_, act, 3).stats.success);
}

TEST_F(PolicyTest, ProactiveRuleWorksAwayFromHumanOrWaits) {
  ProactiveRulePolicy policy;
  ResetResult r = env_.Reset(4);
  // the human at feeder A: the rule must pick work on the B side
  env_.mutable_twin().HoldHuman(kZoneFeederA, 30);
  int a = policy.Act(env_, r.obs, env_.action_mask());
  EXPECT_TRUE(a == kPieceBToBoxR) << env_.cell().ActionName(a);
  // the human in the middle of the bench blocks every piece action: wait
  env_.mutable_twin().HoldHuman(kZoneSlotR, 30);
  EXPECT_EQ(policy.Act(env_, r.obs, env_.action_mask()), kWait);
  GreedyPolicy greedy;
  EXPECT_NE(greedy.Act(env_, r.obs, env_.action_mask()), kWait);
}

}  // namespace
}  // namespace hrc
