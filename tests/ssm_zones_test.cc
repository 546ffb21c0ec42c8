#include "hrc/twin/ssm_zones.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

TEST(SsmZonesTest, OverrideIsAStaircaseOnTheConstantDistance) {
  SsmConfig c;
  c.zone_slow_override = 0.3;
  const ZonesLaw law(c);
  EXPECT_FALSE(law.speed_dependent());
  const double sp = law.ProtectiveDistance(0, Payload::kNone);
  EXPECT_EQ(sp, Iso15066Law(c).ProtectiveDistance(0, Payload::kNone));  // the same S_p
  const SsmMotion rest, fast{2.0, 2.0, Payload::kBox};
  for (const SsmMotion& m : {rest, fast}) {
    EXPECT_EQ(law.TargetOverride(sp - 0.01, m), 0);
    EXPECT_EQ(law.TargetOverride(sp, m), 0.3);
    EXPECT_EQ(law.TargetOverride(sp + 0.34, m), 0.3);
    EXPECT_EQ(law.TargetOverride(sp + 0.35, m), 1);
    // the proximity depth stays linear: the penalty does not follow the staircase
    EXPECT_NEAR(law.Proximity(sp + 0.35 / 4, m), 0.75, 1e-12);
  }
  EXPECT_EQ(MakeZonesLaw(c, RampStopping(c.t_stop))->TargetOverride(sp + 0.1, rest), 0.3);
}

}  // namespace
}  // namespace hrc
