#include "hrc/plan/rollout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "hrc/env/episode.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/registry.h"
#include "test_util.h"

namespace hrc {
namespace {

PolicyFactory Baseline(const std::string& name) {
  return ResolvePolicy(name, hrc_test::MakeConfig());
}

// a short scenario: one crate of A within 12 minutes
Config Small(std::vector<std::string> more = {}) {
  std::vector<std::string> o = {"process.order_crates_a=1", "process.order_crates_b=0",
                                "env.time_limit_min=12", "planner.copies=2"};
  o.insert(o.end(), more.begin(), more.end());
  return hrc_test::MakeConfig(o);
}

// the actions `policy` takes over the episode of `seed`, checking each against the mask (not
// RunEpisode: it stops before stepping an invalid action)
std::vector<int> Actions(const Config& c, Policy* policy, uint64_t seed) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  policy->Reset(seed);
  ResetResult r = env.Reset(seed);
  Observation obs = r.obs;
  ActionMask mask = r.action_mask;
  std::vector<int> actions;
  while (!env.done()) {
    int a = policy->Act(env, obs, mask);
    EXPECT_TRUE(a >= 0 && a < kNumActions && mask[a]) << "invalid action " << a;
    if (a < 0 || a >= kNumActions || !mask[a]) break;
    actions.push_back(a);
    StepResult s = env.Step(a);
    obs = s.obs;
    mask = s.action_mask;
  }
  return actions;
}

class RolloutTest : public hrc_test::MujocoTest {};

TEST_F(RolloutTest, NeverReturnsAnInvalidActionAndFinishes) {
  Config c = Small({"planner.horizon_s=120"});
  for (RolloutFuture f : {RolloutFuture::kSampled, RolloutFuture::kExact}) {
    RolloutPolicy planner(c.planner, Baseline("greedy"), f);
    EXPECT_GT(Actions(c, &planner, 7).size(), 10u);
    EXPECT_GE(planner.last_decision().branches, 2);
  }
}

TEST_F(RolloutTest, BeliefPlannerRunsOnTheFilterAndOnlyWithIt) {
  Config c = Small({"planner.horizon_s=60"});
  RolloutPolicy oracle(c.planner, Baseline("greedy"), RolloutFuture::kBelief);
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  ResetResult r = env.Reset(3);
  EXPECT_THROW(oracle.Act(env, r.obs, r.action_mask), std::invalid_argument);
  Config tracked = Small({"planner.horizon_s=60", "perception.mode=tracked"});
  RolloutPolicy a(tracked.planner, Baseline("greedy"), RolloutFuture::kBelief);
  RolloutPolicy b(tracked.planner, Baseline("greedy"), RolloutFuture::kBelief);
  std::vector<int> first = Actions(tracked, &a, 7);
  EXPECT_GT(first.size(), 10u);
  EXPECT_EQ(Actions(tracked, &b, 7), first);  // a function of the seed alone
}

TEST_F(RolloutTest, UntimedPlannerIsASeedsFunctionThatPlansWithoutTheWorkLeft) {
  // the forks redraw the current task's work times: the same seed makes the same decisions, and
  // some decision differs from the sampled planner's, which keeps the human's true work left
  Config c = Small({"planner.horizon_s=60"});
  RolloutPolicy a(c.planner, Baseline("greedy"), RolloutFuture::kUntimed);
  RolloutPolicy b(c.planner, Baseline("greedy"), RolloutFuture::kUntimed);
  const std::vector<int> first = Actions(c, &a, 7);
  EXPECT_GT(first.size(), 10u);
  EXPECT_EQ(Actions(c, &b, 7), first);
  bool differs = false;
  for (uint64_t seed : {7, 11, 13}) {
    RolloutPolicy untimed(c.planner, Baseline("greedy"), RolloutFuture::kUntimed);
    RolloutPolicy sampled(c.planner, Baseline("greedy"), RolloutFuture::kSampled);
    differs = differs || Actions(c, &untimed, seed) != Actions(c, &sampled, seed);
  }
  EXPECT_TRUE(differs);
}

TEST_F(RolloutTest, ExactCopiesEqualClairvoyant) {
  Config c = Small({"planner.horizon_s=90"});
  PlannerConfig one = c.planner, three = c.planner;
  one.copies = 1;
  three.copies = 3;
  RolloutPolicy clairvoyant(one, Baseline("greedy"), RolloutFuture::kExact);
  RolloutPolicy copies(three, Baseline("greedy"), RolloutFuture::kExact);
  EXPECT_EQ(Actions(c, &copies, 11), Actions(c, &clairvoyant, 11));
}

TEST_F(RolloutTest, DeterministicForASeedAndIndependentOfThreads) {
  Config c = Small({"planner.horizon_s=60"});
  PlannerConfig threaded = c.planner;
  threaded.threads = 3;
  RolloutPolicy a(c.planner, Baseline("random"), RolloutFuture::kSampled);
  RolloutPolicy b(c.planner, Baseline("random"), RolloutFuture::kSampled);
  RolloutPolicy t(threaded, Baseline("random"), RolloutFuture::kSampled);
  std::vector<int> first = Actions(c, &a, 5);
  EXPECT_EQ(Actions(c, &b, 5), first);
  EXPECT_EQ(Actions(c, &t, 5), first);
  EXPECT_EQ(Actions(c, &a, 5), first);  // the same instance again, after Reset
}

TEST_F(RolloutTest, PlanningNeverChangesTheEvaluatedEpisode) {
  // greedy's episode, once plain and once with a planner consulted (and ignored) at every
  // decision: the human's trajectory and every statistic stay the same
  Config c = Small({"planner.horizon_s=60"});
  auto run = [&](bool consult) {
    Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
    RolloutPolicy planner(c.planner, Baseline("greedy"), RolloutFuture::kSampled);
    GreedyPolicy greedy;
    planner.Reset(3);
    std::vector<double> human;
    auto act = [&](const Env& e, const Observation& obs, const ActionMask& mask) {
      if (consult) planner.Act(e, obs, mask);
      return greedy.Act(e, obs, mask);
    };
    RunEpisode(&env, act, 3, [&](const EpisodeStep&) {
      human.push_back(env.twin().human().position[0]);
      human.push_back(env.twin().human().position[1]);
      return true;
    });
    human.push_back(env.stats().sim_s);
    human.push_back(env.stats().halts);
    human.push_back(env.stats().episode_return);
    return human;
  };
  EXPECT_EQ(run(true), run(false));
}

TEST_F(RolloutTest, ClairvoyantImprovesOnItsBase) {
  // the rollout algorithm's improvement property: with the exact model and a horizon to the end
  // of the episode, its return is never below the base policy's
  Config c = Small({"planner.horizon_s=3600", "planner.safety_window_s=3600"});
  for (const char* base : {"greedy", "proactive-rule"}) {
    PlannerConfig p = c.planner;
    p.copies = 1;
    EvalResult with = Evaluate(
        c, "clairvoyant",
        [p, base] {
          return std::make_unique<RolloutPolicy>(p, Baseline(base), RolloutFuture::kExact);
        },
        3, 20, 2);
    EvalResult alone = Evaluate(c, base, Baseline(base), 3, 20, 2);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(with.episodes[i].episode_return, alone.episodes[i].episode_return - 1e-9)
          << base << " episode " << i;
    }
  }
}

TEST_F(RolloutTest, WaitingNeverDodgesTheRiskOfTheNextMotion) {
  // under a strict SSM commissioning every motion near the human risks a halt; with
  // planner.charge_next_motion a Wait's branch is charged for the motion it leads to, so the
  // planner does not wait until the time limit
  Config c =
      Small({"ssm.v_human=2.0", "ssm.t_reaction=0.15", "ssm.t_stop=0.3", "ssm.c_intrusion=0.15",
             "ssm.slow_margin=0.5", "env.time_limit_min=20", "planner.charge_next_motion=true"});
  RolloutPolicy planner(c.planner, Baseline("greedy"), RolloutFuture::kSampled);
  for (uint64_t seed : {1u, 2u}) {
    EpisodeStats stats =
        RunEpisode(std::make_unique<Env>(hrc_test::Cell(), hrc_test::DefaultPlanner(), c).get(),
                   &planner, seed)
            .stats;
    EXPECT_TRUE(stats.success) << "seed " << seed << ": " << stats.waits << " waits";
  }
}

TEST_F(RolloutTest, PlansUnderTheConfigOfTheEpisodeItServes) {
  // one planner instance serving episodes of two configs (as in a sweep) plans each with its own
  // config, the same as a fresh planner would
  Config a = Small({"planner.horizon_s=30"});
  Config b = Small({"planner.horizon_s=30", "ssm.v_human=2.4", "reward.lambda=0.1"});
  RolloutPolicy reused(a.planner, Baseline("greedy"), RolloutFuture::kSampled);
  Actions(a, &reused, 5);
  RolloutPolicy fresh(b.planner, Baseline("greedy"), RolloutFuture::kSampled);
  EXPECT_EQ(Actions(b, &reused, 6), Actions(b, &fresh, 6));
}

TEST_F(RolloutTest, TreeOfDepthOneIsTheRolloutPlanner) {
  Config c = Small({"planner.horizon_s=60"});
  RolloutPolicy rollout(c.planner, Baseline("greedy"), RolloutFuture::kSampled);
  RolloutPolicy tree(c.planner, Baseline("greedy"), RolloutFuture::kSampled, 1);
  EXPECT_EQ(Actions(c, &tree, 4), Actions(c, &rollout, 4));
  EXPECT_THROW(RolloutPolicy(c.planner, Baseline("greedy"), RolloutFuture::kSampled, 0),
               std::invalid_argument);
}

TEST_F(RolloutTest, TreeSearchesTheMotionAfterAWaitAndScoresItsBestSequence) {
  // at the first decision of an episode, with the tree three decisions deep: more branches than
  // one level, the first actions' scores those of their best sequences, and the decision the
  // best first action
  Config c = Small({"planner.horizon_s=60", "planner.tree_width=" + std::to_string(kNumActions)});
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  ResetResult r = env.Reset(8);
  RolloutPolicy one(c.planner, Baseline("greedy"), RolloutFuture::kSampled, 1);
  RolloutPolicy three(c.planner, Baseline("greedy"), RolloutFuture::kSampled, 3);
  one.Reset(8);
  three.Reset(8);
  one.Act(env, r.obs, r.action_mask);
  const int a = three.Act(env, r.obs, r.action_mask);
  const RolloutDecision& d1 = one.last_decision();
  const RolloutDecision& d3 = three.last_decision();
  EXPECT_GT(d3.branches, d1.branches);
  int valid = 0, non_productive = 0;
  for (int i = 0; i < kNumActions; ++i) {
    if (!r.action_mask[i]) continue;
    ++valid;
    non_productive += !env.cell().action(i).productive;
    EXPECT_FALSE(std::isnan(d3.score[i])) << i;
    // a productive first action is not extended: its score is its one-level score, computed
    // with SSM on until its motion has run (here, as in `one`, the action itself)
    if (env.cell().action(i).productive) {
      EXPECT_DOUBLE_EQ(d3.score[i], d1.score[i]) << i;
    }
    EXPECT_LE(d3.score[i], d3.score[a]) << i;
  }
  ASSERT_GT(non_productive, 0);
  EXPECT_EQ(d1.branches, valid * c.planner.copies);
}

TEST_F(RolloutTest, TreeIsDeterministicForASeedAndIndependentOfThreads) {
  Config c = Small({"planner.horizon_s=45"});
  PlannerConfig threaded = c.planner;
  threaded.threads = 3;
  RolloutPolicy a(c.planner, Baseline("greedy"), RolloutFuture::kSampled, 2);
  RolloutPolicy t(threaded, Baseline("greedy"), RolloutFuture::kSampled, 2);
  std::vector<int> first = Actions(c, &a, 5);
  EXPECT_GT(first.size(), 10u);
  EXPECT_EQ(Actions(c, &t, 5), first);
  EXPECT_EQ(Actions(c, &a, 5), first);  // the same instance again, after Reset
}

TEST_F(RolloutTest, TreeNeverStallsUnderAStrictSsm) {
  // the whole order under configs/profiles/strict_ssm.yaml's SSM: the rollout planner waits to
  // the time limit there (seed 1, 2 copies: 238 waits, no success in 60 min, measured); the
  // tree charges a Wait for the motion it chooses after it, without being told to, and
  // finishes (33.65 min, measured)
  Config c =
      hrc_test::MakeConfig({"ssm.v_human=2.0", "ssm.t_reaction=0.15", "ssm.t_stop=0.3",
                            "ssm.c_intrusion=0.15", "ssm.slow_margin=0.5", "planner.copies=2"});
  ASSERT_FALSE(c.planner.charge_next_motion);
  RolloutPolicy planner(c.planner, Baseline("greedy"), RolloutFuture::kSampled, 2);
  EpisodeStats stats =
      RunEpisode(std::make_unique<Env>(hrc_test::Cell(), hrc_test::DefaultPlanner(), c).get(),
                 &planner, 1)
          .stats;
  EXPECT_TRUE(stats.success) << stats.waits << " waits";
}

TEST(RolloutConfigTest, BadPlannerValuesAreRefused) {
  auto message = [](const std::string& o) {
    try {
      LoadConfig("", {o});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(
      message("planner.copies=0"),
      "--set: key 'planner.copies' expects an integer in [1, 256], got '0' (forks per action; "
      "at most 256)");
  EXPECT_EQ(message("planner.horizon_s=-5"),
            "--set: key 'planner.horizon_s' expects a number in [1, 3600], got '-5' (simulated s; "
            "at most an hour ahead)");
  // an empty base is refused at load; a planner as base when the planner is resolved
  // (RegistryTest.UnknownNamesAndPlannersAsBaseAreRefusedNamingTheirSource)
  EXPECT_NE(message("planner.base=").find("key 'planner.base' expects greedy"), std::string::npos);
  EXPECT_NE(message("planner.threads=-1").find("planner.threads"), std::string::npos);
  EXPECT_EQ(
      message("planner.safety_window_s=-1"),
      "--set: key 'planner.safety_window_s' expects a number in [0, 3600], got '-1' (simulated "
      "s, planner.horizon_s or more: all; at most an hour)");
  EXPECT_EQ(message("planner.work_box_s=nan"),
            "--set: key 'planner.work_box_s' expects a number in [0, 600], got 'nan' (robot s per "
            "unit of work; at most 10 min)");
  EXPECT_EQ(message("planner.tree_depth=5"),
            "--set: key 'planner.tree_depth' expects an integer in [1, 4], got '5' (decisions; at "
            "most 4, 9^4 sequences)");
  const std::string actions = std::to_string(kMaxActions);
  EXPECT_EQ(message("planner.tree_width=0"),
            "--set: key 'planner.tree_width' expects an integer in [1, " + actions +
                "], got '0' (sequences; at most every action of a cell (a description has at "
                "most " +
                actions + "))");
}

}  // namespace
}  // namespace hrc
