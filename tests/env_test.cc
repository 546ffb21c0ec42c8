#include "hrc/env/env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "hrc/base/byte_io.h"
#include "hrc/env/episode.h"
#include "hrc/env/policy.h"
#include "hrc/learner/registry.h"
#include "test_util.h"

namespace hrc {
namespace {

class EnvTest : public hrc_test::MujocoTest {
 protected:
  Env MakeEnv(const std::vector<std::string>& overrides = {}) {
    return Env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig(overrides));
  }
  // runs `decisions` greedy decisions of the episode seeded 5 on `env`; returns its reset (not
  // RunEpisode: the callers want the reset's observation, and zero decisions)
  ResetResult StepGreedy(Env* env, int decisions) {
    GreedyPolicy policy;
    ResetResult r = env->Reset(5);
    ActionMask mask = r.action_mask;
    for (int i = 0; i < decisions; ++i) mask = env->Step(policy.Act(*env, r.obs, mask)).action_mask;
    return r;
  }
};

TEST_F(EnvTest, ResetGivesObservationAndMask) {
  Env env = MakeEnv();
  ResetResult r = env.Reset(0);
  EXPECT_EQ(r.obs.size(), static_cast<size_t>(ObsDim(PerceptionMode::kOracle)));
  EXPECT_EQ(r.obs.size(), static_cast<size_t>(ObsDim(env.cell(), PerceptionMode::kOracle)));
  EXPECT_TRUE(r.action_mask[kWait]);
  EXPECT_TRUE(r.action_mask[kPieceAToBoxL]);
  EXPECT_FALSE(r.action_mask[kCrateOut]);
}

TEST_F(EnvTest, InvalidActionIsRejected) {
  Env env = MakeEnv();
  env.Reset(0);
  EXPECT_THROW(env.Step(kCrateOut), std::invalid_argument);
  EXPECT_THROW(env.Step(42), std::invalid_argument);
}

TEST_F(EnvTest, WaitInterruptedWhenHumanLeaves) {
  Env env = MakeEnv();
  env.Reset(0);
  env.mutable_twin().HoldHuman(kZoneSlotL, 3.0);
  StepResult r = env.Step(kWait);
  // the human works 3 s at slot L, then walks off: the wait ends then, not at max_wait (15 s)
  EXPECT_NEAR(r.info.duration_s, 3.0, 0.05);
  EXPECT_EQ(env.stats().waits, 1);
}

TEST_F(EnvTest, WaitEndsAtMaxWait) {
  Env env = MakeEnv({"human.desk_s.min=3600", "human.desk_s.max=3600", "env.max_wait_s=7"});
  env.Reset(0);
  StepResult r = env.Step(kWait);
  EXPECT_NEAR(r.info.duration_s, 7.0, 0.03);
  EXPECT_TRUE(r.info.needless_wait);  // work was possible and the human was far away
}

TEST_F(EnvTest, WaitEndsWhenNewActionBecomesValid) {
  Env env = MakeEnv({"env.max_wait_s=300"});
  env.Reset(0);
  // fill box L with the human at the desk, then wait: the human comes to close the lid, which
  // makes a new action valid for the crate gripper
  Twin& twin = env.mutable_twin();
  twin.HoldHuman(kZoneDesk, 3600);
  for (int i = 0; i < 6; ++i) env.Step(kPieceAToBoxL);
  env.Step(kToolChange);
  twin.HoldHuman(kZoneDesk, 1);
  ASSERT_FALSE(env.action_mask()[kBoxLToCrate]);
  bool became_valid = false;
  for (int k = 0; k < 40 && !became_valid; ++k) {
    StepResult r = env.Step(kWait);
    EXPECT_LT(r.info.duration_s, 300);
    became_valid = r.action_mask[kBoxLToCrate];
  }
  EXPECT_TRUE(became_valid);
  EXPECT_TRUE(Line(twin.state()).closed(kLeft));
}

TEST_F(EnvTest, RewardOfAPieceMatchesHandComputation) {
  Env env = MakeEnv({"human.desk_s.min=3600", "human.desk_s.max=3600"});
  env.Reset(0);
  StepResult r = env.Step(kPieceAToBoxL);
  // no proximity, no halts: living penalty plus one piece
  EXPECT_NEAR(r.reward, -0.01 * r.info.duration_s + 0.05, 1e-9);
  EXPECT_FALSE(r.terminated);
  EXPECT_FALSE(r.truncated);
  StepResult t = env.Step(kToolChange);
  EXPECT_TRUE(t.info.redundant_tool_change);  // the component gripper still had work
  EXPECT_NEAR(t.reward, -0.01 * t.info.duration_s - 0.2, 1e-9);
}

TEST_F(EnvTest, SameSeedGivesIdenticalEpisode) {
  for (Physics physics : {Physics::kKinematic, Physics::kDynamic}) {
    std::vector<double> rewards[2];
    EpisodeStats stats[2];
    for (int run = 0; run < 2; ++run) {
      Config c = hrc_test::MakeConfig({"env.time_limit_min=5"});
      c.env.physics = physics;
      Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
      GreedyPolicy greedy;
      stats[run] = RunEpisode(&env, &greedy, 77, [&](const EpisodeStep& step) {
                     rewards[run].push_back(step.result->reward);
                     return true;
                   }).stats;
    }
    EXPECT_EQ(rewards[0], rewards[1]);
    EXPECT_EQ(stats[0].halts, stats[1].halts);
    EXPECT_EQ(stats[0].min_separation_m, stats[1].min_separation_m);
    EXPECT_TRUE(stats[0].decisions > 10);
  }
}

TEST_F(EnvTest, RandomizedConditionsAreDrawnPerEpisodeFromTheSeed) {
  Config c = hrc_test::MakeConfig({"randomize.ssm.v_human.min=1.0", "randomize.ssm.v_human.max=2.4",
                                   "randomize.human.walk_speed.max.min=1.4",
                                   "randomize.human.walk_speed.max.max=2.0"});
  Validate(c);
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  std::set<double> seen;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    env.Reset(seed);
    const TwinConditions& drawn = env.twin().conditions();
    EXPECT_GE(drawn.ssm.v_human, 1.0);
    EXPECT_LE(drawn.ssm.v_human, 2.4);
    EXPECT_GE(drawn.human.walk_speed.max, 1.4);
    EXPECT_EQ(drawn.human.walk_speed.min, c.human.walk_speed.min);
    EXPECT_EQ(drawn.ssm.v_human, DrawRandomized(c, seed).ssm.v_human);
    EXPECT_DOUBLE_EQ(env.twin().ssm().config().v_human, drawn.ssm.v_human);  // the SSM in force
    seen.insert(drawn.ssm.v_human);
  }
  EXPECT_EQ(seen.size(), 20u);
  // the observation carries the protective distance of the episode's SSM
  Config fixed = hrc_test::MakeConfig({"ssm.v_human=1.0"});
  Env slow(hrc_test::Cell(), hrc_test::DefaultPlanner(), fixed);
  Config strict_config = hrc_test::MakeConfig({"ssm.v_human=2.4"});
  Env strict(hrc_test::Cell(), hrc_test::DefaultPlanner(), strict_config);
  EXPECT_NE(slow.Reset(3).obs, strict.Reset(3).obs);
}

TEST_F(EnvTest, EpisodeTruncatedAtTimeLimit) {
  Env env = MakeEnv({"env.time_limit_min=2"});
  env.Reset(0);
  StepResult r;
  while (!env.done()) r = env.Step(kWait);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_NEAR(env.stats().sim_s, 120, 0.05);
  EXPECT_THROW(env.Step(kWait), std::logic_error);
}

TEST_F(EnvTest, TerminateOnHalt) {
  Env env = MakeEnv({"env.terminate_on_halt=true", "reward.terminal_penalty=10"});
  GreedyPolicy greedy;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    StepResult s;  // the last step
    RunEpisode(&env, &greedy, seed, [&](const EpisodeStep& step) {
      s = *step.result;
      return true;
    });
    if (s.info.halts > 0) {
      EXPECT_TRUE(s.terminated);
      EXPECT_FALSE(s.info.success);
      EXPECT_EQ(env.stats().halts, 1);
      EXPECT_LT(s.reward, -10 + 1);  // includes the terminal penalty
      return;
    }
  }
  FAIL() << "greedy never halted in 5 episodes";
}

TEST_F(EnvTest, ObservationStaysInNormalizedRange) {
  Env env = MakeEnv();
  const auto& table = ObservationTable();
  for (uint64_t seed = 0; seed < 3; ++seed) {
    RandomPolicy policy;
    // every step's observation in range, and as BuildObservation makes it (to the first failure)
    auto check = [&](const Observation& obs) {
      std::vector<float> out(obs.size());
      std::vector<double> raw(obs.size());
      BuildObservation(env.obs_context(), out.data(), raw.data());
      int k = 0;
      for (const ObsField& f : table) {
        for (int i = 0; i < f.size; ++i, ++k) {
          ASSERT_GE(obs[k], -1.0f);
          ASSERT_LE(obs[k], 1.0f);
          ASSERT_EQ(out[k], obs[k]);
          if (!f.clipped) {
            ASSERT_GE(raw[k], f.lo - 1e-9) << f.name << "[" << i << "]";
            ASSERT_LE(raw[k], f.hi + 1e-9) << f.name << "[" << i << "]";
          }
        }
      }
    };
    RunEpisode(&env, &policy, seed, [&](const EpisodeStep& step) {
      check(step.result->obs);
      return !HasFatalFailure();
    });
    if (HasFatalFailure()) return;
  }
}

TEST_F(EnvTest, TrackedModeObservesTheTrackerAndStaysInRange) {
  Env env = MakeEnv({"perception.mode=tracked"});
  GreedyPolicy policy;
  ASSERT_EQ(env.Reset(3).obs.size(), static_cast<size_t>(ObsDim(PerceptionMode::kTracked)));
  double worst = 0;
  // the first 120 decisions (to the first failure)
  auto check = [&](const Observation& obs) {
    ASSERT_EQ(obs.size(), static_cast<size_t>(ObsDim(PerceptionMode::kTracked)));
    for (float v : obs) {
      ASSERT_GE(v, -1.0f);
      ASSERT_LE(v, 1.0f);
    }
    // the reported position is where the human was a latency ago, plus noise: within the
    // distance walked in the report's age and a few noise std
    const TrackerView view = env.tracker_view();
    const Point2& h = env.twin().human().position;
    const double err = std::hypot(view.position[0] - h[0], view.position[1] - h[1]);
    worst = std::max(worst, err - 2.0 * view.age_s);
    double total = 0;
    for (double b : env.intent_estimate().belief) total += b;
    ASSERT_NEAR(total, 1, 1e-9);
  };
  RunEpisode(&env, &policy, 3, [&](const EpisodeStep& step) {
    check(step.result->obs);
    return !HasFatalFailure() && step.index + 1 < 120;
  });
  if (HasFatalFailure()) return;
  EXPECT_LT(worst, 4 * 0.05 * std::sqrt(2.0));
}

TEST_F(EnvTest, FilterCalibrationBinsEveryEndedWalkAndStayByItsPrediction) {
  // the same bins computed by hand from every tick's estimate and the true human
  Env env = MakeEnv({"perception.mode=tracked", "perception.intent_leave_model=conditional"});
  struct Tick {
    double t, predicted;
    bool walking;
  };
  std::vector<Tick> ticks;
  std::array<ProbabilityBin, kReliabilityBins> zone{};
  env.on_tick = [&](const Twin& twin) {
    const IntentEstimate e = env.intent_estimate();
    const bool walking = twin.human().walking;
    ticks.push_back({twin.time(), walking ? e.arrive_s : e.leave_s, walking});
    if (!walking) return;
    for (int z = 0; z < kNumHumanZones; ++z) {
      ProbabilityBin& b = zone[std::min(kReliabilityBins - 1, int(e.belief[z] * kReliabilityBins))];
      ++b.count;
      b.predicted += e.belief[z];
      b.hits += z == twin.human().target_zone();
    }
  };
  GreedyPolicy policy;
  RunEpisode(&env, &policy, 5, [](const EpisodeStep& step) { return step.index + 1 < 150; });
  std::array<TimeBin, kTimeBins> arrival{}, departure{};
  size_t start = 0;
  int walks = 0, stays = 0;
  for (size_t i = 1; i <= ticks.size(); ++i) {
    if (i < ticks.size() && ticks[i].walking == ticks[start].walking) continue;
    if (i == ticks.size()) break;  // the walk or stay still going on is censored
    // ticks[start, i) is one walk or stay; it ended at tick i
    const bool walking = ticks[start].walking;
    walks += walking, stays += !walking;
    for (size_t k = start; k < i; ++k) {
      const double width = walking ? kArrivalBinS : kDepartureBinS;
      const int bin = std::min(kTimeBins - 1, static_cast<int>(ticks[k].predicted / width));
      TimeBin& b = walking ? arrival[bin] : departure[bin];
      ++b.count;
      b.predicted += ticks[k].predicted;
      b.observed += ticks[i].t - ticks[k].t;
    }
    start = i;
  }
  ASSERT_GT(walks, 5);
  ASSERT_GT(stays, 5);
  const FilterCalibration& c = env.calibration();
  for (int b = 0; b < kTimeBins; ++b) {
    EXPECT_EQ(c.arrival[b].count, arrival[b].count) << b;
    EXPECT_NEAR(c.arrival[b].predicted, arrival[b].predicted, 1e-6) << b;
    EXPECT_NEAR(c.arrival[b].observed, arrival[b].observed, 1e-6) << b;
    EXPECT_EQ(c.departure[b].count, departure[b].count) << b;
    EXPECT_NEAR(c.departure[b].predicted, departure[b].predicted, 1e-6) << b;
    EXPECT_NEAR(c.departure[b].observed, departure[b].observed, 1e-6) << b;
  }
  for (int b = 0; b < kReliabilityBins; ++b) {
    EXPECT_EQ(c.zone[b].count, zone[b].count) << b;
    EXPECT_EQ(c.zone[b].hits, zone[b].hits) << b;
    EXPECT_NEAR(c.zone[b].predicted, zone[b].predicted, 1e-6) << b;
  }
}

TEST_F(EnvTest, PerceptionLogHoldsTheLastStepsTicks) {
  Env env = MakeEnv({"perception.mode=tracked"});
  GreedyPolicy policy;
  long delivered = 0;
  double t0 = -1;  // the time of the decision (-1: none yet)
  auto act = [&](const Env& e, const Observation& obs, const ActionMask& mask) {
    if (t0 < 0) {
      EXPECT_TRUE(env.perception_log().ticks.empty());  // just reset
    }
    t0 = env.twin().time();
    return policy.Act(e, obs, mask);
  };
  // the log after each of the first 30 decisions (to the first failure)
  auto check = [&] {
    const PerceptionLog& log = env.perception_log();
    ASSERT_FALSE(log.ticks.empty());
    // one entry per tick of the step, the last at the decision, the line as it is now
    const double dt = env.twin().config().env.control_dt;
    EXPECT_NEAR(log.ticks.front().t, t0 + dt, 1e-9);
    EXPECT_EQ(log.ticks.back().t, env.twin().time());
    EXPECT_NEAR(log.ticks.size() * dt, env.twin().time() - t0, 1e-6);
    EXPECT_EQ(Line(log.ticks.back().line).feeder(kTypeA), Line(env.twin().state()).feeder(kTypeA));
    EXPECT_EQ(Line(log.ticks.back().line).feeder(kTypeB), Line(env.twin().state()).feeder(kTypeB));
    int arrived = 0;
    for (const PerceptionTick& k : log.ticks) {
      EXPECT_EQ(k.first_arrived, arrived);
      arrived += k.num_arrived;
    }
    EXPECT_EQ(arrived, static_cast<int>(log.arrived.size()));
    delivered += arrived;
    if (!log.arrived.empty()) {
      EXPECT_EQ(log.arrived.back().t, env.tracker_view().measured_t);
    }
  };
  RunEpisode(&env, act, 8, [&](const EpisodeStep& step) {
    check();
    return !HasFatalFailure() && step.index + 1 < 30;
  });
  if (HasFatalFailure()) return;
  // every measurement the tracker delivered, once (the first is the exact start)
  const TrackerState& tracker = env.perception().tracker;
  EXPECT_EQ(delivered, tracker.measurements - tracker.in_flight.count);
  // a new episode, or a restored state, starts an empty log; oracle mode keeps none
  env.Restore(env.Snapshot());
  EXPECT_TRUE(env.perception_log().ticks.empty());
  Env oracle = MakeEnv();
  ResetResult r = oracle.Reset(8);
  oracle.Step(policy.Act(oracle, r.obs, r.action_mask));
  EXPECT_TRUE(oracle.perception_log().ticks.empty());
}

TEST_F(EnvTest, PerceptionDoesNotChangeTheEpisode) {
  // the tracker and filter have their own stream and only feed the observation: a policy that
  // reads the twin makes the same episode in both modes
  auto episode = [&](const std::string& mode) {
    Env env = MakeEnv({"perception.mode=" + mode});
    GreedyPolicy policy;
    const EpisodeStats stats = RunEpisode(&env, &policy, 11).stats;
    return std::make_pair(stats.sim_s, stats.halts);
  };
  EXPECT_EQ(episode("oracle"), episode("tracked"));
}

TEST_F(EnvTest, TrackedStateIsAValue) {
  Env env = MakeEnv({"perception.mode=tracked"});
  GreedyPolicy policy;
  const ResetResult r = StepGreedy(&env, 15);
  const EnvState saved = env.Snapshot();
  const EnvState from_bytes = EnvStateFromBytes(env.twin().model(), EnvStateToBytes(saved));
  auto run = [&](const EnvState& state) {
    // from a restored state, not a reset (so not RunEpisode)
    env.Restore(state);
    std::vector<Observation> out;
    ActionMask m = env.action_mask();
    for (int i = 0; i < 15 && !env.done(); ++i) {
      StepResult s = env.Step(policy.Act(env, r.obs, m));
      m = s.action_mask;
      out.push_back(s.obs);
    }
    return out;
  };
  const std::vector<Observation> a = run(saved);
  EXPECT_EQ(run(saved), a);
  EXPECT_EQ(run(from_bytes), a);
}

constexpr uint32_t kTwo = 2;

TEST_F(EnvTest, CurriculumEpisodesObserveTheHumanFsmsTruthInTheTrackedLayout) {
  Env env = MakeEnv({"perception.mode=tracked"});
  const PerceptionMode mode = PerceptionMode::kTracked;
  std::vector<float> obs(env.obs_dim());
  std::vector<double> raw(env.obs_dim());
  auto at = [&](const char* name) { return raw[FieldOffset(mode, name)]; };
  // share 1: every episode holds the truth, at every decision
  env.set_truth_share(1);
  StepGreedy(&env, 0);
  ASSERT_TRUE(env.truth_fields());
  int walking = 0, working = 0;
  GreedyPolicy policy;
  ActionMask mask = env.action_mask();
  // not RunEpisode: it goes on from the reset checked above, 40 decisions into the episode
  for (int i = 0; i < 40; ++i) {
    env.Observe(obs.data(), raw.data());
    const HumanState& h = env.twin().human();
    const int target = h.target_zone();
    for (int z = 0; z < kNumHumanZones; ++z) {
      EXPECT_EQ(raw[FieldOffset(mode, "zone_posterior") + z], z == target ? 1 : 0);
    }
    EXPECT_EQ(at("measured_position"), h.position[0]);
    EXPECT_EQ(at("measurement_age"), 0);
    EXPECT_EQ(at("standing"), h.walking ? 0 : 1);
    if (h.walking) {
      const Point2& p = env.twin().human_fsm().ZonePoint(target);
      const double arrive = std::hypot(p[0] - h.position[0], p[1] - h.position[1]) / h.speed;
      EXPECT_NEAR(at("arrive_s"), arrive, 1e-9);
      EXPECT_NEAR(at("leave_s"), arrive + h.legs[h.leg].work_s, 1e-9);
      ++walking;
    } else {
      EXPECT_EQ(at("arrive_s"), 0);
      EXPECT_NEAR(at("leave_s"), h.work_left, 1e-9);
      EXPECT_NEAR(at("standing_s"), h.legs[h.leg].work_s - h.work_left, 1e-9);
      ++working;
    }
    if (h.leg + 1 < h.num_legs) {
      EXPECT_EQ(raw[FieldOffset(mode, "next_zone_posterior") + h.legs[h.leg + 1].zone], 1);
    }
    mask = env.Step(policy.Act(env, obs, mask)).action_mask;
  }
  EXPECT_GT(working, 0);
  EXPECT_GT(walking, 0);
  // the choice is part of the state
  EXPECT_TRUE(
      EnvStateFromBytes(env.twin().model(), EnvStateToBytes(env.Snapshot())).logic.truth_fields);
  // share 0 (the default): the filter's estimate
  env.set_truth_share(0);
  StepGreedy(&env, 5);
  ASSERT_FALSE(env.truth_fields());
  env.Observe(obs.data(), raw.data());
  const IntentEstimate e = env.intent_estimate();
  EXPECT_EQ(at("leave_s"), e.leave_s);
  EXPECT_EQ(raw[FieldOffset(mode, "zone_posterior")], e.belief[0]);
  // share 1/2: about half the seeds, the same ones every time
  env.set_truth_share(0.5);
  int truth = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    env.Reset(seed);
    const bool first = env.truth_fields();
    env.Reset(seed);
    EXPECT_EQ(env.truth_fields(), first);
    truth += first;
  }
  EXPECT_NEAR(truth, 100, 25);
}

// the bytes of `state` in field format `version`, as the builds that wrote it did: the format
// tag, the version, the twin and the environment's field lists as of that version
std::string BytesOfFieldFormat(const EnvState& state, uint32_t version) {
  ByteWriter w;
  w.Put(uint64_t{0x4852434556530003ULL});  // "HRCEVS" v3, the field-by-field tag
  w.Put(version);
  PutTwinState(state.twin, &w);
  EnvLogic logic = state.logic;
  FieldWriter(&w, version)(logic);
  return w.bytes();
}

TEST_F(EnvTest, StateBytesOfOlderFieldFormatsLoadWithTheNewerFieldsEmpty) {
  // format 1: before the goal filter's calibration; 2: before its remembered stays
  Env env = MakeEnv({"perception.mode=tracked"});
  StepGreedy(&env, 15);
  const EnvState saved = env.Snapshot();
  const IntentState& intent = saved.logic.perception.intent;
  ASSERT_GT(saved.logic.calibration.departure[0].count + saved.logic.calibration.pending[0].count +
                saved.logic.calibration.zone[0].count,
            0);
  int stays = 0;
  for (int n : intent.seen.count) stays += n;
  ASSERT_GT(stays, 0);
  ASSERT_EQ(BytesOfFieldFormat(saved, 3), EnvStateToBytes(saved));  // this build's format
  const EnvState v1 = EnvStateFromBytes(env.twin().model(), BytesOfFieldFormat(saved, 1));
  EXPECT_EQ(v1.logic.calibration.zone[0].count, 0);
  EXPECT_EQ(v1.logic.calibration.departure[0].count, 0);
  const EnvState v2 = EnvStateFromBytes(env.twin().model(), BytesOfFieldFormat(saved, 2));
  EXPECT_EQ(v2.logic.calibration.zone[0].count, saved.logic.calibration.zone[0].count);
  for (const EnvState* old : {&v1, &v2}) {
    EXPECT_EQ(old->logic.stats.ticks, saved.logic.stats.ticks);
    EXPECT_EQ(old->logic.perception.intent.standing_s, intent.standing_s);
    EXPECT_EQ(old->logic.perception.intent.belief, intent.belief);
    EXPECT_EQ(old->logic.perception.intent.seen.count, (std::array<int, kMaxZones>{}));
  }
  // a newer version number on older bytes is refused rather than misread
  std::string bytes = BytesOfFieldFormat(saved, 1);
  std::memcpy(&bytes[sizeof(uint64_t)], &kTwo, sizeof kTwo);  // after the format tag
  EXPECT_THROW(EnvStateFromBytes(env.twin().model(), bytes), std::exception);
  bytes = BytesOfFieldFormat(saved, 2);
  const uint32_t three = 3;
  std::memcpy(&bytes[sizeof(uint64_t)], &three, sizeof three);
  EXPECT_THROW(EnvStateFromBytes(env.twin().model(), bytes), std::exception);
}

}  // namespace
}  // namespace hrc

namespace hrc {
namespace {

// every decision's observation and reward, and the end of the episode, for one episode
std::vector<std::string> Trace(bool skip, const char* policy_name, uint64_t seed) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(),
          hrc_test::MakeConfig({std::string("env.skip_free_ticks=") + (skip ? "true" : "false"),
                                "env.time_limit_min=20"}));
  std::unique_ptr<Policy> policy = ResolvePolicy(policy_name, hrc_test::MakeConfig())();
  std::vector<std::string> trace;
  auto bytes = [](const auto& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0]));
  };
  RunEpisode(&env, policy.get(), seed, [&](const EpisodeStep& step) {
    const StepResult& s = *step.result;
    trace.push_back(bytes(s.obs) + std::string(reinterpret_cast<const char*>(&s.reward), 8));
    return true;
  });
  // the end: statistics, the twin's logic and MuJoCo's kinematics
  const EpisodeStats& st = env.stats();
  const Twin& t = env.twin();
  const std::vector<double> end = {st.sim_s,
                                   double(st.halts),
                                   st.halted_s,
                                   st.slowed_s,
                                   st.min_separation_m,
                                   st.episode_return,
                                   double(st.decisions),
                                   double(st.ticks),
                                   t.separation(),
                                   t.time(),
                                   t.human().position[0],
                                   t.human().position[1]};
  trace.push_back(bytes(end) + bytes(t.q_ref()));
  const mjModel* m = t.model();
  const mjData* d = t.data();
  trace.push_back(std::string(reinterpret_cast<const char*>(d->qpos), 8 * m->nq) +
                  std::string(reinterpret_cast<const char*>(d->xpos), 24 * m->nbody) +
                  std::string(reinterpret_cast<const char*>(d->geom_xpos), 24 * m->ngeom) +
                  std::string(reinterpret_cast<const char*>(d->site_xpos), 24 * m->nsite));
  return trace;
}

TEST_F(EnvTest, SkippingFreeTicksIsBitIdentical) {
  for (const char* policy : {"greedy", "proactive-rule", "random"}) {
    for (uint64_t seed : {1u, 2u}) {
      std::vector<std::string> skipped = Trace(true, policy, seed);
      std::vector<std::string> ticked = Trace(false, policy, seed);
      ASSERT_EQ(skipped.size(), ticked.size()) << policy << " seed " << seed;
      for (size_t i = 0; i < skipped.size(); ++i) {
        ASSERT_EQ(skipped[i], ticked[i]) << policy << " seed " << seed << " decision " << i;
      }
    }
  }
}

}  // namespace
}  // namespace hrc
