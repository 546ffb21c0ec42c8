#include "hrc/env/observation.h"

#include <gtest/gtest.h>

#include <set>

#include "hrc/env/env.h"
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

TEST(ObservationTest, PerceivedFieldsAndGroupsFillWithoutATwin) {
  // perceived: exactly tracked mode's human and intent fields
  for (PerceptionMode mode : {PerceptionMode::kOracle, PerceptionMode::kTracked}) {
    for (const ObsField& f : ObservationTable(mode)) {
      const std::string g = f.group;
      EXPECT_EQ(IsPerceived(mode, f),
                mode == PerceptionMode::kTracked && (g == kHumanGroup || g == kIntentGroup))
          << f.name;
    }
  }
  EXPECT_EQ(FieldOffset(PerceptionMode::kOracle, "tcp_position"), 0);
  EXPECT_EQ(FieldOffset(PerceptionMode::kOracle, "rail_position"), 3);
  EXPECT_EQ(FieldOffset(PerceptionMode::kTracked, "no_such_field"), -1);
  // the line and perceived groups from a context without a twin, at their offsets
  const PerceptionMode mode = PerceptionMode::kTracked;
  ProcessConfig process;
  ProcessState line;
  line.feeder = {3, 7};
  line.slot[1].fill = process.box_capacity / 2;
  TrackerView view;
  view.position = {1.5, -0.5};
  view.age_s = 0.25;
  IntentEstimate intent;
  intent.belief.fill(0);
  intent.belief[kZoneShelf] = 1;
  intent.standing_zone = kZoneShelf;
  ObsContext c;
  c.mode = mode;
  c.line = &line;
  c.process = &process;
  c.tracker = &view;
  c.intent = &intent;
  c.rail_x = 0.5;
  std::vector<double> raw(ObsDim(mode), -7.0);
  FillGroup(c, kLineGroup, raw.data());
  FillGroup(c, kHumanGroup, raw.data());
  FillGroup(c, kIntentGroup, raw.data());
  EXPECT_EQ(raw[FieldOffset(mode, "feeder_level") + 1], 7);
  EXPECT_EQ(raw[FieldOffset(mode, "slot_fill") + 1],
            double(process.box_capacity / 2) / process.box_capacity);
  EXPECT_EQ(raw[FieldOffset(mode, "measured_position")], 1.5);
  EXPECT_EQ(raw[FieldOffset(mode, "measurement_age")], 0.25);
  EXPECT_EQ(raw[FieldOffset(mode, "dx_to_robot")], 1.0);  // 1.5 - rail 0.5
  EXPECT_EQ(raw[FieldOffset(mode, "zone_posterior") + kZoneShelf], 1);
  EXPECT_EQ(raw[FieldOffset(mode, "standing")], 1);
  EXPECT_EQ(raw[FieldOffset(mode, "tcp_position")], -7.0);  // another group: untouched
  // normalization as BuildObservation does it, clipped
  const Observation obs = NormalizeObservation(mode, raw.data());
  EXPECT_FLOAT_EQ(obs[FieldOffset(mode, "feeder_level") + 1], 2 * 7 / 12.0 - 1);
  EXPECT_EQ(obs[FieldOffset(mode, "tcp_position")], -1.0f);
}

}  // namespace
}  // namespace hrc
