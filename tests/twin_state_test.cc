#include "hrc/twin/twin_state.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/byte_io.h"
#include "hrc/twin/twin.h"
#include "test_util.h"

namespace hrc {
namespace {

using hrc_test::RunTicks;
using hrc_test::Trace;

class TwinStateFormatTest : public hrc_test::MujocoTest,
                            public ::testing::WithParamInterface<Physics> {
 protected:
  Config ConfigFor() const {
    Config c = hrc_test::MakeConfig();
    c.env.physics = GetParam();
    return c;
  }
};

TEST_P(TwinStateFormatTest, StateSurvivesBytes) {
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), ConfigFor());
  Twin b(hrc_test::Cell(), hrc_test::DefaultPlanner(), ConfigFor());
  a.Reset(4);
  RunTicks(&a, 333, 1);
  ByteWriter w;
  PutTwinState(a.Snapshot(), &w);
  ByteReader r(w.bytes(), "test state");
  b.Restore(GetTwinState(b.model(), &r));
  EXPECT_TRUE(r.done());
  EXPECT_TRUE(RunTicks(&a, 800, 9) == RunTicks(&b, 800, 9));
  // truncated bytes are refused with a clear error
  std::string cut = w.bytes().substr(0, w.bytes().size() / 2);
  ByteReader bad(cut, "test state");
  EXPECT_THROW(GetTwinState(b.model(), &bad), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(BothModes, TwinStateFormatTest,
                         ::testing::Values(Physics::kKinematic, Physics::kDynamic),
                         [](const auto& info) { return std::string(PhysicsName(info.param)); });

class PhysicsStateTest : public hrc_test::MujocoTest {};

TEST_F(PhysicsStateTest, RestoreRefusesAStateOfAnotherModel) {
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  a.Reset(1);
  TwinState s = a.Snapshot();
  std::string bytes = s.physics.ToBytes();
  bytes.resize(bytes.size() - 8);
  EXPECT_THROW(s.physics.FromBytes(a.model(), bytes), std::invalid_argument);
  EXPECT_THROW(a.Restore(TwinState()), std::invalid_argument);
}

}  // namespace
}  // namespace hrc
