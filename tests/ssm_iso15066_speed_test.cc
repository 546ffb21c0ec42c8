#include "hrc/twin/ssm_iso15066_speed.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

TEST(SsmIso15066SpeedTest, DistancesFollowTheSpeedAndThePayloadsStop) {
  SsmConfig c;  // v_h 1.6, T_r 0.1, T_s 0.25, C 0.1, Z_d 0.05, Z_r 0.02, slow margin 0.35
  StoppingModel stopping = RampStopping(c.t_stop);
  stopping.time_s[PayloadIndex(Payload::kBox)] = 0.4;
  stopping.distance_per_speed_s[PayloadIndex(Payload::kBox)] = 0.3;
  const Iso15066SpeedLaw law(c, stopping);
  EXPECT_TRUE(law.speed_dependent());
  // S_p(v) = 0.73 + 0.225 v with the ramp's stop; 0.97 + 0.4 v with the box's
  EXPECT_NEAR(law.ProtectiveDistance(0, Payload::kNone), 0.73, 1e-12);
  EXPECT_NEAR(law.ProtectiveDistance(1.0, Payload::kNone), 0.955, 1e-12);
  EXPECT_NEAR(law.ProtectiveDistance(1.0, Payload::kBox), 1.37, 1e-12);
  // the slowing distance reads the speed at override 1, not the measured one
  EXPECT_NEAR(law.SlowDistance({1.0, 0.0, Payload::kNone}), 1.305, 1e-12);
  EXPECT_NEAR(law.TargetOverride(1.0, {1.0, 0.5, Payload::kNone}), 0.27 / 0.575, 1e-12);
  EXPECT_EQ(law.TargetOverride(0.9, {1.0, 1.0, Payload::kNone}), 0);  // inside S_p(1.0)
}

TEST(SsmIso15066SpeedTest, FreeDistanceBoundsEveryMotionUpToTheSpeed) {
  SsmConfig c;
  const Iso15066SpeedLaw law(c, RampStopping(c.t_stop));
  // below ssm.v_robot the nominal slowing distance 0.8425 + 0.35 holds; above it the speed's
  EXPECT_NEAR(law.FreeDistance(0, Payload::kNone), 1.1925, 1e-12);
  EXPECT_NEAR(law.FreeDistance(2.0, Payload::kNone), 0.73 + 0.45 + 0.35, 1e-12);
  // beyond it every motion no faster than the bound is free: override 1, proximity 0
  for (double bound : {0.0, 0.5, 1.0, 2.0}) {
    const double free = law.FreeDistance(bound, Payload::kNone);
    for (int k = 0; k <= 10; ++k) {
      const double v1 = bound * k / 10;
      for (double v : {0.0, v1}) {
        const SsmMotion m{v1, v, Payload::kNone};
        EXPECT_EQ(law.TargetOverride(free, m), 1) << bound << " " << v1;
        EXPECT_EQ(law.Proximity(free, m), 0) << bound << " " << v1;
      }
    }
  }
  EXPECT_EQ(MakeIso15066SpeedLaw(c, RampStopping(c.t_stop))->FreeDistance(2.0, Payload::kNone),
            law.FreeDistance(2.0, Payload::kNone));
}

}  // namespace
}  // namespace hrc
