#include "hrc/twin/twin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <thread>

#include "hrc/base/byte_io.h"
#include "test_util.h"

namespace hrc {
namespace {

class TwinTest : public hrc_test::MujocoTest {
 protected:
  // a human that stays at the desk: far from every robot path
  static Config FarHuman(Physics physics) {
    Config c = hrc_test::MakeConfig({"human.desk_s.min=3600", "human.desk_s.max=3600"});
    c.env.physics = physics;
    return c;
  }
  static void RunAction(Twin* twin, int action) {
    twin->StartAction(action);
    for (int i = 0; i < 100000 && twin->busy(); ++i) twin->Tick();
  }
};

TEST_F(TwinTest, IdleRobotNextToHumanIsNotHalted) {
  Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  twin.Reset(1);
  twin.HoldHuman(kZoneSlotL, 60);
  for (int i = 0; i < 500; ++i) twin.Tick();
  EXPECT_LT(twin.separation(), twin.ssm().SlowDistance());  // the human is close
  EXPECT_EQ(twin.counters().halts, 0);
  EXPECT_EQ(twin.counters().halted_s, 0);
}

TEST_F(TwinTest, HaltCountedWhenHumanStopsRobotMidMotion) {
  Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), FarHuman(Physics::kKinematic));
  twin.Reset(1);
  twin.StartAction(kPieceAToBoxL);
  for (int i = 0; i < 50; ++i) twin.Tick();  // 1 s into the transfer to feeder A
  ASSERT_TRUE(twin.busy());
  ASSERT_EQ(twin.counters().halts, 0);
  twin.HoldHuman(kZoneFeederA, 4.0);
  JointVector frozen{};
  for (int i = 0; i < 100; ++i) {
    twin.Tick();
    if (i == 50) frozen = twin.q_ref();
  }
  EXPECT_EQ(twin.counters().halts, 1);
  EXPECT_EQ(twin.speed_override(), 0);
  EXPECT_EQ(twin.q_ref(), frozen);  // the robot stands still mid-air
  EXPECT_GT(twin.counters().halted_s, 1.0);
  for (int i = 0; i < 100000 && twin.busy(); ++i) twin.Tick();
  EXPECT_FALSE(twin.busy());  // the human left, the action finished
  EXPECT_EQ(Line(twin.state()).fill(kLeft), 1);
}

TEST_F(TwinTest, FidelityModesGiveSameTaskDurations) {
  // with no human near, both modes follow the same timing: durations agree within one tick
  Twin kin(hrc_test::Cell(), hrc_test::DefaultPlanner(), FarHuman(Physics::kKinematic));
  Twin dyn(hrc_test::Cell(), hrc_test::DefaultPlanner(), FarHuman(Physics::kDynamic));
  kin.Reset(3);
  dyn.Reset(3);
  const double tick = kin.config().env.control_dt;
  double max_joint_error = 0;
  for (int action : {kPieceAToBoxL, kPieceBToBoxR, kToolChange, kToolChange, kPieceAToBoxL}) {
    const double planned = kin.PlanFor(action).duration;
    double t0 = kin.time();
    RunAction(&kin, action);
    double kin_s = kin.time() - t0;
    t0 = dyn.time();
    dyn.StartAction(action);
    while (dyn.busy()) {
      dyn.Tick();
      for (int j = 0; j < kRobotDof; ++j) {
        double q = dyn.data()->qpos[hrc_test::Cell()->qpos_adr[j]];
        max_joint_error = std::max(max_joint_error, std::abs(q - dyn.q_ref()[j]));
      }
    }
    double dyn_s = dyn.time() - t0;
    EXPECT_NEAR(kin_s, dyn_s, tick + 1e-9) << kin.process().cell().ActionName(action);
    EXPECT_NEAR(kin_s, planned, tick + 1e-9) << kin.process().cell().ActionName(action);
  }
  EXPECT_EQ(kin.counters().halts + dyn.counters().halts, 0);
  EXPECT_LT(max_joint_error, 0.01) << "dynamic-mode servo tracking error (rad)";
  EXPECT_FALSE(dyn.physics_fault());
  for (int w = 0; w < mjNWARNING; ++w) EXPECT_EQ(dyn.data()->warning[w].number, 0) << w;
}

using hrc_test::RunTicks;
using hrc_test::Trace;

class TwinStateTest : public TwinTest, public ::testing::WithParamInterface<Physics> {
 protected:
  Config ConfigFor() const {
    Config c = hrc_test::MakeConfig();
    c.env.physics = GetParam();
    return c;
  }
};

TEST_P(TwinStateTest, RestoreGivesTheSameFutureBitForBit) {
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), ConfigFor());
  Twin b(hrc_test::Cell(), hrc_test::DefaultPlanner(), ConfigFor());
  a.Reset(11);
  b.Reset(99);  // another episode entirely
  Rng pick(5);
  for (int round = 0; round < 3; ++round) {
    RunTicks(&a, 200 + static_cast<int>(pick.Next() % 800), round);  // a random point mid-episode
    TwinState state = a.Snapshot();
    b.Restore(state);
    const Trace ta = RunTicks(&a, 1500, 100 + round);
    const Trace tb = RunTicks(&b, 1500, 100 + round);
    for (size_t k = 0; k < ta.values.size(); ++k) {
      ASSERT_EQ(ta.values[k], tb.values[k])
          << "round " << round << " value " << k % 14 << " tick " << k / 14;
    }
  }
}

TEST_P(TwinStateTest, RestoreIntoATwinOnAnotherThread) {
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), ConfigFor());
  a.Reset(3);
  RunTicks(&a, 700, 1);
  const TwinState state = a.Snapshot();
  Trace there;
  std::thread worker([&] {
    Twin b(hrc_test::Cell(), hrc_test::DefaultPlanner(), ConfigFor());
    b.Restore(state);
    there = RunTicks(&b, 1000, 2);
  });
  worker.join();
  EXPECT_TRUE(RunTicks(&a, 1000, 2) == there);
}

INSTANTIATE_TEST_SUITE_P(BothModes, TwinStateTest,
                         ::testing::Values(Physics::kKinematic, Physics::kDynamic),
                         [](const auto& info) { return std::string(PhysicsName(info.param)); });

TEST_F(TwinTest, HumanForkKeepsThePresentAndDrawsANewHumanFuture) {
  Config c = hrc_test::MakeConfig({"human.desk_s.min=2", "human.desk_s.max=4"});
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  Twin b(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  a.Reset(21);
  RunTicks(&a, 400, 1);
  const TwinState present = a.Snapshot();
  b.Fork(present, 12345);
  // the present is the same: robot, line, where the human is and what it is doing
  EXPECT_EQ(b.time(), a.time());
  EXPECT_EQ(b.human().position, a.human().position);
  EXPECT_EQ(b.human().task, a.human().task);
  EXPECT_EQ(b.q_ref(), a.q_ref());
  for (int i = 0; i < b.model()->nq; ++i) EXPECT_EQ(b.data()->qpos[i], a.data()->qpos[i]);
  // the weights were re-drawn: they are not the episode's
  EXPECT_NE(b.human().weight, a.human().weight);
  // the human's future differs; an exact restore would not
  const Trace fa = RunTicks(&a, 3000, 7), fb = RunTicks(&b, 3000, 7);
  EXPECT_FALSE(fa == fb);
  b.Restore(present);
  a.Restore(present);
  EXPECT_TRUE(RunTicks(&a, 3000, 7) == RunTicks(&b, 3000, 7));
  // the same fork seed gives the same fork
  a.Fork(present, 12345);
  b.Fork(present, 12345);
  EXPECT_TRUE(RunTicks(&a, 2000, 8) == RunTicks(&b, 2000, 8));
}

TEST_F(TwinTest, BypassedSsmIgnoresTheHumanUntilRestore) {
  // the human works at slot L, right where A->L places: under SSM the robot slows or halts
  Config c = hrc_test::MakeConfig({});
  Twin guarded(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  Twin bypassed(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  guarded.Reset(0);
  guarded.HoldHuman(kZoneSlotL, 600);
  const TwinState start = guarded.Snapshot();
  bypassed.Restore(start);
  bypassed.BypassSsm();
  EXPECT_TRUE(bypassed.ssm_bypassed());
  auto run = [](Twin* t) {
    t->StartAction(kPieceAToBoxL);
    int ticks = 0;
    while (t->busy() && ticks < 100000) {
      t->Tick();
      ++ticks;
    }
    return ticks;
  };
  const double nominal = bypassed.PlanFor(kPieceAToBoxL).duration;
  const int slow = run(&guarded), fast = run(&bypassed);
  EXPECT_GT(guarded.counters().slowed_s + guarded.counters().halted_s, 1.0);
  // bypassed: full speed, nothing counted, the same work done
  EXPECT_LT(fast, slow);
  EXPECT_EQ(bypassed.counters().halts, 0);
  EXPECT_EQ(bypassed.counters().slowed_s, 0);
  EXPECT_EQ(bypassed.counters().proximity_s, 0);
  EXPECT_EQ(Line(bypassed.state()).placed(kTypeA), Line(guarded.state()).placed(kTypeA));
  EXPECT_EQ(Line(bypassed.state()).placed(kTypeB), Line(guarded.state()).placed(kTypeB));
  // the nominal duration of the plan
  EXPECT_NEAR(fast * c.env.control_dt, nominal, c.env.control_dt);
  // a restore brings SSM back: the same future as the guarded twin
  bypassed.Restore(start);
  EXPECT_FALSE(bypassed.ssm_bypassed());
  EXPECT_EQ(run(&bypassed), slow);
  // what-if simulation is kinematic only
  Twin dynamic(hrc_test::Cell(), hrc_test::DefaultPlanner(),
               hrc_test::MakeConfig({"env.physics=dynamic"}));
  dynamic.Reset(0);
  EXPECT_THROW(dynamic.BypassSsm(), std::logic_error);
}

TEST_F(TwinTest, RestoreCarriesTheEpisodesConditions) {
  const Config config = hrc_test::MakeConfig();
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  Twin b(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  TwinConditions strict{config.human, config.ssm};
  strict.ssm.v_human = 2.4;
  strict.human.walk_speed = {1.8, 1.8};
  a.Reset(5, strict);
  b.Reset(5);
  EXPECT_GT(a.ssm().ProtectiveDistance(), b.ssm().ProtectiveDistance());
  for (int i = 0; i < 300; ++i) a.Tick();
  // restored directly and through bytes: the SSM and the human of the state's conditions
  ByteWriter w;
  PutTwinState(a.Snapshot(), &w);
  ByteReader r(w.bytes(), "test state");
  b.Restore(GetTwinState(b.model(), &r));
  EXPECT_TRUE(b.conditions() == strict);
  EXPECT_DOUBLE_EQ(b.ssm().ProtectiveDistance(), a.ssm().ProtectiveDistance());
  for (int i = 0; i < 2000; ++i) {
    a.Tick();
    b.Tick();
  }
  EXPECT_EQ(a.human().position, b.human().position);
  EXPECT_EQ(a.separation(), b.separation());
  // a plain reset is back under the config's conditions
  b.Reset(5);
  EXPECT_TRUE(b.conditions() == (TwinConditions{config.human, config.ssm}));
  EXPECT_DOUBLE_EQ(b.ssm().config().v_human, config.ssm.v_human);
}

// The speed-dependent SSM's promise (ISO/TS 15066): while the robot approaches the human inside
// its own S_p it brakes at the full rate, and it never approaches closer than C + Z_d + Z_r (the
// separation S_p keeps beyond the human's and the robot's travel during the stop). Random valid
// actions keep the robot moving near the human; both fidelity modes, many episodes.
class SpeedSsmTest : public TwinTest, public ::testing::WithParamInterface<Physics> {};

TEST_P(SpeedSsmTest, TheRobotNeverApproachesInsideItsProtectiveDistance) {
  const bool dynamic = GetParam() == Physics::kDynamic;
  // dynamic mode: the commissioned masses and the stopping table measured with them
  Config c =
      dynamic ? LoadConfig(HRC_SOURCE_DIR "/configs/commission.yaml",
                           {"ssm.stopping_table=" HRC_SOURCE_DIR "/configs/stopping/default.csv"})
              : hrc_test::MakeConfig({"ssm.model=iso15066_speed"});
  c.env.physics = GetParam();
  Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  const double dt = c.env.control_dt;
  const double keep = c.ssm.c_intrusion + c.ssm.z_human + c.ssm.z_robot;
  const int episodes = dynamic ? 6 : 40, ticks = 9000;  // 3 simulated minutes each
  long approaching = 0, inside = 0, halts = 0;
  double closest = 1e9;
  for (int e = 0; e < episodes; ++e) {
    twin.Reset(500 + e);
    Rng rng(e);
    for (int i = 0; i < ticks; ++i) {
      if (!twin.busy()) {
        ActionMask mask = twin.process().Mask(twin.state());
        std::vector<int> valid;
        for (int a = 0; a < kNumActions; ++a) {
          if (mask[a] && a != kWait) valid.push_back(a);
        }
        twin.StartAction(valid[rng.Next() % valid.size()]);
      }
      const double before = twin.speed_override();
      const long skipped = twin.skipped_ticks();
      twin.Tick();
      // a skipped tick proved the robot free of the slowing distance at any speed it can have
      if (twin.skipped_ticks() != skipped) continue;
      const double v = twin.approach_speed(), d = twin.separation();
      if (v <= 0) continue;
      if (v > 0.01) ++approaching;  // (not the servos' ringing at rest)
      closest = std::min(closest, d);
      if (d < twin.protective_distance()) {
        ++inside;
        ASSERT_EQ(twin.speed_override(), std::max(0.0, before - dt / c.ssm.t_stop))
            << "episode " << e << " tick " << i << ": inside S_p " << twin.protective_distance()
            << " at " << d << " m, approaching at " << v << " m/s, not braking";
      }
    }
    halts += twin.counters().halts;
  }
  // the test has teeth: the robot approached the human often and was stopped inside S_p
  EXPECT_GT(approaching, 1000);
  EXPECT_GT(inside, 0);
  EXPECT_GT(halts, 0);
  EXPECT_GE(closest, keep) << "the robot approached the human to " << closest << " m";
  std::printf("%s: %ld approaching ticks, %ld inside S_p, %ld halts, closest approach %.3f m\n",
              PhysicsName(GetParam()), approaching, inside, halts, closest);
}

INSTANTIATE_TEST_SUITE_P(BothModes, SpeedSsmTest,
                         ::testing::Values(Physics::kKinematic, Physics::kDynamic),
                         [](const auto& info) { return std::string(PhysicsName(info.param)); });

TEST_F(TwinTest, PayloadMassIsSimulatedInDynamicModeOnly) {
  // carrying a crate of 8 kg, the stretched arm sags under its servos' lag; without mass the
  // poses agree; kinematic mode ignores mass
  auto run = [](Physics physics, double mass) {
    Config c = hrc_test::MakeConfig({"process.crate_mass=" + std::to_string(mass)});
    c.env.physics = physics;
    Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
    twin.Reset(1);
    TwinState s = twin.Snapshot();
    s.logic.payload = Payload::kCrate;
    twin.Restore(s);
    twin.StartAction(kPieceAToBoxL);
    double error = 0;
    for (int i = 0; i < 100; ++i) {
      twin.Tick();
      for (int j = 1; j < kRobotDof; ++j) {
        const double q = twin.data()->qpos[hrc_test::Cell()->qpos_adr[j]];
        error = std::max(error, std::abs(q - twin.q_ref()[j]));
      }
    }
    return error;
  };
  EXPECT_GT(run(Physics::kDynamic, 8), 1.5 * run(Physics::kDynamic, 0));
  EXPECT_EQ(run(Physics::kKinematic, 8), run(Physics::kKinematic, 0));
}

TEST(TwinFaultTest, PhysicsBlowUpIsDetected) {
  // a servo far too stiff for the time step: the twin reports a fault instead of crashing
  std::string xml = DefaultCellXml();
  std::string from = "joint=\"wrist_3\" gainprm=\"800\" biasprm=\"0 -800 -40\"";
  ASSERT_NE(xml.find(from), std::string::npos);
  xml.replace(xml.find(from), from.size(),
              "joint=\"wrist_3\" gainprm=\"1e9\" biasprm=\"0 -1e9 -10\"");
  std::string path = testing::TempDir() + "/unstable.xml";
  std::ofstream(path) << xml;
  auto cell = CellModel::Load(path);
  auto planner = std::make_shared<const Planner>(cell, RobotConfig{});
  Config c = hrc_test::MakeConfig({"env.physics=dynamic"});
  Twin twin(cell, planner, c);
  twin.Reset(0);
  twin.StartAction(kPieceAToBoxL);
  for (int i = 0; i < 2000 && !twin.physics_fault(); ++i) twin.Tick();
  EXPECT_TRUE(twin.physics_fault());
}

TEST(TwinFaultTest, TimestepMustDivideTheControlTick) {
  std::string xml = DefaultCellXml();
  std::string from = "timestep=\"0.004\"";
  xml.replace(xml.find(from), from.size(), "timestep=\"0.003\"");
  std::string path = testing::TempDir() + "/dt3ms.xml";
  std::ofstream(path) << xml;
  auto cell = CellModel::Load(path);
  auto planner = std::make_shared<const Planner>(cell, RobotConfig{});
  try {
    Twin twin(cell, planner, hrc_test::MakeConfig({}));
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()),
              path +
                  ": option timestep=0.003 must divide env.control_dt=0.02 (a control tick is "
                  "a whole number of physics steps)");
  }
  // 0.002 divides it
  xml.replace(xml.find("timestep=\"0.003\""), 17, "timestep=\"0.002\"");
  std::ofstream(path) << xml;
  cell = CellModel::Load(path);
  EXPECT_NO_THROW(Twin(cell, planner, hrc_test::MakeConfig({})));
}

}  // namespace
}  // namespace hrc
