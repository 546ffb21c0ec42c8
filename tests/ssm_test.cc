#include "hrc/twin/ssm.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hrc {
namespace {

TEST(SsmTest, ProtectiveDistanceMatchesHandComputation) {
  SsmConfig c;  // v_h 1.6, v_r 0.5, T_r 0.1, T_s 0.25, C 0.1, Z_d 0.05, Z_r 0.02
  Ssm ssm(c);
  // 1.6 * 0.35 + 0.5 * 0.1 + 0.5 * 0.25 / 2 + 0.1 + 0.05 + 0.02 = 0.8425
  EXPECT_NEAR(ssm.ProtectiveDistance(), 0.8425, 1e-12);
  EXPECT_NEAR(ssm.SlowDistance(), 0.8425 + 0.35, 1e-12);
  c.v_human = 2.0;
  c.t_stop = 0.5;
  c.v_robot = 1.0;
  // 2 * 0.6 + 1 * 0.1 + 1 * 0.5 / 2 + 0.17 = 1.72
  EXPECT_NEAR(Ssm(c).ProtectiveDistance(), 1.72, 1e-12);
}

TEST(SsmTest, PointToBoxDistance) {
  Aabb box{{0, 0, 0.9}, {0.25, 0.2, 0.9}};
  double inside[3] = {0.1, 0.1, 1.0};
  EXPECT_DOUBLE_EQ(PointAabbDistance(inside, box), 0);
  double front[3] = {0, -1.2, 1.0};  // 1.0 in front of the y face
  EXPECT_NEAR(PointAabbDistance(front, box), 1.0, 1e-12);
  double corner[3] = {0.25 + 0.3, 0.2 + 0.4, 1.0};  // 3-4-5 off the vertical edge
  EXPECT_NEAR(PointAabbDistance(corner, box), 0.5, 1e-12);
  double above[3] = {0, 0, 2.0};
  EXPECT_NEAR(PointAabbDistance(above, box), 0.2, 1e-12);
}

TEST(SsmTest, CapsuleToBoxDistance) {
  Aabb box{{0, 0, 0.9}, {0.25, 0.2, 0.9}};
  // a horizontal capsule along x at y = 1, radius 0.1: 0.8 - 0.1 from the y face
  Capsule c{{-2, 1, 1}, {2, 1, 1}, 0.1};
  EXPECT_NEAR(CapsuleAabbDistance(c, box), 0.7, 1e-6);
  // a diagonal segment whose closest point is inside its span: from (1, 1) to (2, 0) at z 1
  Capsule d{{1, 1, 1}, {2, 0, 1}, 0.0};
  // nearest box corner (0.25, 0.2): distance to line x + y = 2 is |0.45 - 2| / sqrt(2)
  EXPECT_NEAR(CapsuleAabbDistance(d, box), 1.55 / std::sqrt(2.0), 1e-6);
  // overlapping
  Capsule e{{0, -1, 1}, {0, 1, 1}, 0.05};
  EXPECT_DOUBLE_EQ(CapsuleAabbDistance(e, box), 0);
  // a sphere
  Capsule s{{0, -1.2, 1}, {0, -1.2, 1}, 0.3};
  EXPECT_NEAR(CapsuleAabbDistance(s, box), 0.7, 1e-9);
}

TEST(SsmTest, ContinuousOverrideIsLinearInSlowZone) {
  SsmConfig c;
  Ssm ssm(c);
  const double sp = ssm.ProtectiveDistance();
  EXPECT_EQ(ssm.TargetOverride(sp - 0.01), 0);
  EXPECT_EQ(ssm.Zone(sp - 0.01), SsmZone::kStop);
  EXPECT_NEAR(ssm.TargetOverride(sp + 0.35 / 2), 0.5, 1e-12);
  EXPECT_EQ(ssm.Zone(sp + 0.1), SsmZone::kSlow);
  EXPECT_EQ(ssm.TargetOverride(sp + 0.36), 1);
  EXPECT_EQ(ssm.Zone(sp + 0.36), SsmZone::kFree);
  EXPECT_NEAR(ssm.Proximity(sp + 0.35 / 4), 0.75, 1e-12);
  EXPECT_EQ(ssm.Proximity(sp - 1), 1);
  EXPECT_EQ(ssm.Proximity(sp + 1), 0);
}

TEST(SsmTest, ZoneModelIsAStaircase) {
  SsmConfig c;
  c.model = SsmModel::kZones;
  c.zone_slow_override = 0.3;
  Ssm ssm(c);
  const double sp = ssm.ProtectiveDistance();
  EXPECT_EQ(ssm.TargetOverride(sp + 0.01), 0.3);
  EXPECT_EQ(ssm.TargetOverride(sp + 0.34), 0.3);
  EXPECT_EQ(ssm.TargetOverride(sp - 0.01), 0);
  EXPECT_EQ(ssm.TargetOverride(sp + 0.4), 1);
}

TEST(SsmTest, RampLimitsOverrideRate) {
  SsmConfig c;
  c.t_stop = 0.25;  // full stop from 1 takes 0.25 s
  c.ramp_up = 2.0;
  Ssm ssm(c);
  EXPECT_NEAR(ssm.Ramp(1.0, 0.0, 0.02), 1.0 - 0.08, 1e-12);
  EXPECT_NEAR(ssm.Ramp(0.0, 1.0, 0.02), 0.04, 1e-12);
  EXPECT_NEAR(ssm.Ramp(0.5, 0.49, 0.02), 0.49, 1e-12);  // within one tick's reach
  double o = 1;
  int ticks = 0;
  while (o > 0) {
    o = ssm.Ramp(o, 0, 0.02);
    ++ticks;
  }
  EXPECT_EQ(ticks, 13);  // ceil(0.25 / 0.02)
}

TEST(SsmTest, CapsuleToBoxClosestPoints) {
  Aabb box{{0, 0, 0.9}, {0.25, 0.2, 0.9}};
  // the horizontal capsule at y = 1: its closest surface point is 0.1 below its axis, facing the
  // box's y face at y = 0.2
  Capsule c{{-2, 1, 1}, {2, 1, 1}, 0.1};
  double robot[3], human[3];
  EXPECT_NEAR(CapsuleAabbClosest(c, box, robot, human), 0.7, 1e-9);
  EXPECT_NEAR(robot[1], 0.9, 1e-9);
  EXPECT_NEAR(human[1], 0.2, 1e-9);
  EXPECT_NEAR(robot[2], 1.0, 1e-9);
  EXPECT_NEAR(human[2], 1.0, 1e-9);
  EXPECT_GE(robot[0], -0.25 - 1e-9);
  EXPECT_LE(robot[0], 0.25 + 1e-9);
  // the same distance as CapsuleAabbDistance, bit for bit
  Capsule d{{1, 1, 1}, {2, 0, 1}, 0.05};
  EXPECT_EQ(CapsuleAabbClosest(d, box, robot, human), CapsuleAabbDistance(d, box));
}

TEST(SsmTest, SpeedModelMatchesHandComputation) {
  SsmConfig c;  // v_h 1.6, T_r 0.1, T_s 0.25, C 0.1, Z_d 0.05, Z_r 0.02, slow margin 0.35
  c.model = SsmModel::kIso15066Speed;
  Ssm ssm(c);  // the ramp's stop: T_s 0.25, S_s = v 0.25 / 2
  ASSERT_TRUE(ssm.speed_dependent());
  // S_p(v) = 1.6 (0.1 + 0.25) + v 0.1 + v 0.125 + 0.17 = 0.73 + 0.225 v
  EXPECT_NEAR(ssm.ProtectiveDistance(0, Payload::kNone), 0.73, 1e-12);
  EXPECT_NEAR(ssm.ProtectiveDistance(1.0, Payload::kNone), 0.955, 1e-12);
  // at ssm.v_robot it is the constant model's S_p (the nominal distance)
  EXPECT_NEAR(ssm.ProtectiveDistance(), 0.8425, 1e-12);
  EXPECT_NEAR(ssm.ProtectiveDistance(0.5, Payload::kNone), Ssm(SsmConfig()).ProtectiveDistance(),
              1e-12);
  // slowing starts at S_p(v_1) + margin = 0.955 + 0.35 for a robot approaching at 1 m/s
  const SsmMotion fast{1.0, 0.5, Payload::kNone};
  EXPECT_NEAR(ssm.SlowDistance(fast), 1.305, 1e-12);
  EXPECT_EQ(ssm.TargetOverride(1.31, fast), 1);
  // in between: (d - S_p(0)) / (S_p(v_1) - S_p(0) + margin) = 0.27 / 0.575
  EXPECT_NEAR(ssm.TargetOverride(1.0, fast), 0.27 / 0.575, 1e-12);
  EXPECT_NEAR(ssm.Proximity(1.0, fast), 1 - 0.27 / 0.575, 1e-12);
  // a protective stop below S_p at the measured speed: S_p(1.0) = 0.955 > 0.9
  EXPECT_EQ(ssm.TargetOverride(0.9, {1.0, 1.0, Payload::kNone}), 0);
  // the same separation at half the speed: S_p(0.5) = 0.8425 <= 0.9, slowed, not stopped
  EXPECT_NEAR(ssm.TargetOverride(0.9, {1.0, 0.5, Payload::kNone}), 0.17 / 0.575, 1e-12);
  // moving away counts as zero speed: free outside S_p(0), stopped inside it
  const SsmMotion away{0, 0, Payload::kNone};
  EXPECT_EQ(ssm.TargetOverride(0.75, away), 1);
  EXPECT_EQ(ssm.Proximity(0.75, away), 0);
  EXPECT_EQ(ssm.TargetOverride(0.7, away), 0);
  EXPECT_EQ(ssm.Proximity(0.7, away), 1);
}

TEST(SsmTest, SpeedModelReadsThePayloadsStoppingModel) {
  SsmConfig c;
  c.model = SsmModel::kIso15066Speed;
  StoppingModel stopping = RampStopping(c.t_stop);
  stopping.time_s[PayloadIndex(Payload::kBox)] = 0.4;
  stopping.distance_per_speed_s[PayloadIndex(Payload::kBox)] = 0.3;
  Ssm ssm(c, stopping);
  // with the box: 1.6 (0.1 + 0.4) + 0.17 = 0.97 at rest, + 1.0 (0.1 + 0.3) at 1 m/s
  EXPECT_NEAR(ssm.ProtectiveDistance(0, Payload::kBox), 0.97, 1e-12);
  EXPECT_NEAR(ssm.ProtectiveDistance(1.0, Payload::kBox), 1.37, 1e-12);
  // the other payloads keep the ramp's stop
  EXPECT_NEAR(ssm.ProtectiveDistance(1.0, Payload::kPiece), 0.955, 1e-12);
  // the constant models ignore the motion and the stopping model
  c.model = SsmModel::kIso15066;
  Ssm constant(c, stopping);
  EXPECT_EQ(constant.ProtectiveDistance(1.0, Payload::kBox), constant.ProtectiveDistance());
  EXPECT_EQ(constant.TargetOverride(1.0, {2.0, 2.0, Payload::kBox}), constant.TargetOverride(1.0));
}

TEST(SsmTest, SpeedModelKeepsTheSeparationConsistentWithItsOwnSpeed) {
  // at any separation beyond S_p(0), an override at or below the allowed one never has the robot
  // inside its own S_p (no protective stop), and the allowed override shrinks as the robot gets
  // closer
  SsmConfig c;
  c.model = SsmModel::kIso15066Speed;
  Ssm ssm(c);
  for (double v1 : {0.2, 0.5, 1.0, 2.0}) {
    double last = 0;
    for (double d = 0.73; d < 2.5; d += 0.01) {  // from S_p(0): below it the robot stands
      const double o = ssm.TargetOverride(d, {v1, 0, Payload::kNone});
      EXPECT_GE(o, last) << "v1 " << v1 << " d " << d;
      last = o;
      EXPECT_LE(ssm.ProtectiveDistance(o * v1, Payload::kNone) + o * c.slow_margin, d + 1e-12);
      if (o > 0) {
        EXPECT_EQ(ssm.TargetOverride(d, {v1, o * v1, Payload::kNone}), o) << "v1 " << v1;
      }
    }
  }
}

}  // namespace
}  // namespace hrc
