#include "hrc/observation.h"

#include <gtest/gtest.h>

#include <set>

#include "hrc/env.h"
#include "test_util.h"

namespace hrc {
namespace {

TEST(ObservationTest, TablesAddUpAndNamesAreUnique) {
  for (PerceptionMode mode : {PerceptionMode::kOracle, PerceptionMode::kTracked}) {
    int total = 0;
    std::set<std::string> names;
    for (const ObsField& f : ObservationTable(mode)) {
      total += f.size;
      EXPECT_TRUE(names.insert(f.name).second) << f.name;
      EXPECT_LT(f.lo, f.hi) << f.name;
    }
    EXPECT_EQ(total, ObsDim(mode));
  }
  // the oracle layout is the one every checkpoint before perception modes was trained on
  EXPECT_EQ(ObsDim(PerceptionMode::kOracle), 63);
  EXPECT_EQ(ObsDim(PerceptionMode::kTracked), 65);
}

TEST(ObservationTest, TrackedLayoutHoldsNoFsmInternals) {
  std::set<std::string> tracked;
  for (const ObsField& f : ObservationTable(PerceptionMode::kTracked)) tracked.insert(f.name);
  for (const char* internal :
       {"target_zone", "activity", "walking", "task_time_left", "position", "velocity"}) {
    EXPECT_EQ(tracked.count(internal), 0u) << internal;
  }
  for (const char* sensed : {"measured_position", "measured_velocity", "measurement_age",
                             "zone_posterior", "arrive_s", "leave_s", "feeder_level"}) {
    EXPECT_EQ(tracked.count(sensed), 1u) << sensed;
  }
}

TEST(ObservationTest, MarkdownHasARowPerField) {
  std::string md = ObservationTableMarkdown();
  size_t rows = 0;
  for (char c : md) rows += c == '\n';
  EXPECT_EQ(rows, ObservationTable().size() + 2);
  EXPECT_NE(md.find("`speed_override`"), std::string::npos);
}

TEST(ObservationTest, NormalizationMapsRangeOntoMinusOneOne) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  ResetResult r = env.Reset(0);
  // fields looked up by name: rail at 0 -> 0; override 1 -> 1; feeder full -> 1; time 0 -> -1
  int offset = 0;
  for (const ObsField& f : ObservationTable()) {
    std::string n = f.name;
    if (n == "rail_position") {
      EXPECT_FLOAT_EQ(r.obs[offset], 0);
    }
    if (n == "speed_override") {
      EXPECT_FLOAT_EQ(r.obs[offset], 1);
    }
    if (n == "feeder_level") {
      EXPECT_FLOAT_EQ(r.obs[offset], 1);
    }
    if (n == "elapsed") {
      EXPECT_FLOAT_EQ(r.obs[offset], -1);
    }
    if (n == "mounted_tool") {
      EXPECT_FLOAT_EQ(r.obs[offset], 1);
      EXPECT_FLOAT_EQ(r.obs[offset + 1], -1);
    }
    offset += f.size;
  }
}

}  // namespace
}  // namespace hrc
