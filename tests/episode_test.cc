#include "hrc/env/episode.h"

#include <gtest/gtest.h>

#include <vector>

#include "test_util.h"

namespace hrc {
namespace {

class EpisodeTest : public hrc_test::MujocoTest {
 protected:
  Env MakeEnv() {
    return Env(hrc_test::Cell(), hrc_test::DefaultPlanner(),
               hrc_test::MakeConfig({"env.time_limit_min=8"}));
  }
};

// what the episode loop does, written out by hand: the actions, observations and rewards
struct HandRun {
  std::vector<int> actions;
  std::vector<Observation> obs;  // the observation each action was chosen from
  std::vector<double> rewards;
  EpisodeStats stats;
};

HandRun HandLoop(Env* env, Policy* policy, uint64_t seed) {
  HandRun run;
  policy->Reset(seed);
  ResetResult r = env->Reset(seed);
  Observation obs = r.obs;
  ActionMask mask = r.action_mask;
  while (!env->done()) {
    const int a = policy->Act(*env, obs, mask);
    run.actions.push_back(a);
    run.obs.push_back(obs);
    StepResult s = env->Step(a);
    run.rewards.push_back(s.reward);
    obs = s.obs;
    mask = s.action_mask;
  }
  run.stats = env->stats();
  return run;
}

TEST_F(EpisodeTest, RunsTheSameEpisodeAsTheHandWrittenLoopAndTheHookSeesEveryStep) {
  Env env = MakeEnv();
  // random: the policy's own stream must be reset with the seed, as by hand
  RandomPolicy policy;
  const HandRun hand = HandLoop(&env, &policy, 21);
  ASSERT_GT(hand.actions.size(), 10u);
  std::vector<int> actions;
  std::vector<double> rewards;
  std::vector<Observation> next_obs;
  int expected_index = 0;
  const EpisodeRun run = RunEpisode(&env, &policy, 21, [&](const EpisodeStep& step) {
    EXPECT_EQ(step.index, expected_index++);
    actions.push_back(step.action);
    rewards.push_back(step.result->reward);
    next_obs.push_back(step.result->obs);
    return true;
  });
  EXPECT_TRUE(run.done);
  EXPECT_EQ(run.steps, static_cast<int>(hand.actions.size()));
  EXPECT_EQ(actions, hand.actions);
  EXPECT_EQ(rewards, hand.rewards);
  // the observation a step returns is the one the next action is chosen from
  for (size_t i = 0; i + 1 < hand.obs.size(); ++i) EXPECT_EQ(next_obs[i], hand.obs[i + 1]) << i;
  double total = 0;
  for (double r : hand.rewards) total += r;
  EXPECT_EQ(run.reward, total);
  EXPECT_EQ(run.stats.episode_return, hand.stats.episode_return);
  EXPECT_EQ(run.stats.sim_s, hand.stats.sim_s);
  EXPECT_EQ(run.stats.halts, hand.stats.halts);
  EXPECT_EQ(run.stats.decisions, hand.stats.decisions);
  // without a hook, the same episode
  const EpisodeRun plain = RunEpisode(&env, &policy, 21);
  EXPECT_EQ(plain.steps, run.steps);
  EXPECT_EQ(plain.reward, run.reward);
  EXPECT_EQ(plain.stats.sim_s, run.stats.sim_s);
}

TEST_F(EpisodeTest, ActIsCalledBeforeEveryStepWithTheCurrentObservationAndMask) {
  Env env = MakeEnv();
  GreedyPolicy greedy;
  const HandRun hand = HandLoop(&env, &greedy, 5);
  std::vector<Observation> seen;
  int hooked = 0;
  const EpisodeRun run = RunEpisode(
      &env,
      [&](const Env& e, const Observation& obs, const ActionMask& mask) {
        EXPECT_EQ(&e, &env);
        EXPECT_EQ(mask, env.action_mask());
        EXPECT_EQ(static_cast<int>(seen.size()), hooked);  // act, then the hook, per decision
        seen.push_back(obs);
        return greedy.Act(e, obs, mask);
      },
      5, [&](const EpisodeStep&) { return ++hooked > 0; });
  EXPECT_EQ(seen, hand.obs);
  EXPECT_EQ(hooked, run.steps);
  EXPECT_EQ(run.stats.episode_return, hand.stats.episode_return);
}

TEST_F(EpisodeTest, TheHookStopsTheRunWhereItReturnsFalse) {
  Env env = MakeEnv();
  GreedyPolicy greedy;
  const HandRun hand = HandLoop(&env, &greedy, 9);
  ASSERT_GT(hand.actions.size(), 7u);
  int calls = 0;
  const EpisodeRun run = RunEpisode(&env, &greedy, 9, [&](const EpisodeStep& step) {
    ++calls;
    return step.index < 6;
  });
  EXPECT_EQ(calls, 7);  // steps 0..6: the hook's false at step 6 ends the run after it
  EXPECT_EQ(run.steps, 7);
  EXPECT_FALSE(run.done);
  EXPECT_FALSE(env.done());
  double total = 0;
  for (int i = 0; i < 7; ++i) total += hand.rewards[i];
  EXPECT_EQ(run.reward, total);
  EXPECT_EQ(run.stats.decisions, 7);
  // a hook that stops at the episode's last step: the run is still done
  const EpisodeRun last = RunEpisode(&env, &greedy, 9, [&](const EpisodeStep& step) {
    return step.index + 1 < static_cast<int>(hand.actions.size());
  });
  EXPECT_TRUE(last.done);
  EXPECT_EQ(last.steps, static_cast<int>(hand.actions.size()));
}

}  // namespace
}  // namespace hrc
