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

}  // namespace
}  // namespace hrc
