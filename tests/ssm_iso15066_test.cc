#include "hrc/twin/ssm_iso15066.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

TEST(SsmIso15066Test, ConstantDistanceMatchesHandComputation) {
  SsmConfig c;  // v_h 1.6, v_r 0.5, T_r 0.1, T_s 0.25, C 0.1, Z_d 0.05, Z_r 0.02, margin 0.35
  const Iso15066Law law(c);
  EXPECT_FALSE(law.speed_dependent());
  // 1.6 * 0.35 + 0.5 * 0.1 + 0.5 * 0.25 / 2 + 0.17 = 0.8425, whatever the speed and payload
  EXPECT_NEAR(law.ProtectiveDistance(0, Payload::kNone), 0.8425, 1e-12);
  EXPECT_EQ(law.ProtectiveDistance(2.0, Payload::kCrate),
            law.ProtectiveDistance(0, Payload::kNone));
  EXPECT_NEAR(law.SlowDistance({2.0, 2.0, Payload::kBox}), 0.8425 + 0.35, 1e-12);
  EXPECT_NEAR(law.FreeDistance(3.0, Payload::kCrate), 0.8425 + 0.35, 1e-12);
}

TEST(SsmIso15066Test, OverrideIsLinearInTheSlowingZoneAndIgnoresTheMotion) {
  SsmConfig c;
  const Iso15066Law law(c);
  const double sp = law.ProtectiveDistance(0, Payload::kNone);
  const SsmMotion rest, fast{2.0, 2.0, Payload::kCrate};
  for (const SsmMotion& m : {rest, fast}) {
    EXPECT_EQ(law.TargetOverride(sp - 0.01, m), 0);
    EXPECT_EQ(law.TargetOverride(sp, m), 0);  // S_p itself is the slowing zone's start
    EXPECT_NEAR(law.TargetOverride(sp + 0.35 / 2, m), 0.5, 1e-12);
    EXPECT_EQ(law.TargetOverride(sp + 0.35, m), 1);
    EXPECT_NEAR(law.Proximity(sp + 0.35 / 4, m), 0.75, 1e-12);
    EXPECT_EQ(law.Proximity(sp - 1, m), 1);
    EXPECT_EQ(law.Proximity(sp + 1, m), 0);
  }
}

TEST(SsmIso15066Test, FactoryIgnoresTheStoppingModel) {
  SsmConfig c;
  StoppingModel slow = RampStopping(1.0);
  slow.distance_per_speed_s.fill(2.0);
  const std::unique_ptr<SsmLaw> law = MakeIso15066Law(c, slow);
  EXPECT_EQ(law->ProtectiveDistance(1.0, Payload::kBox),
            Iso15066Law(c).ProtectiveDistance(1.0, Payload::kBox));
}

}  // namespace
}  // namespace hrc
