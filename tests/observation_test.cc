#include "hrc/env/observation.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "hrc/env/env.h"
#include "hrc/env/policy.h"
#include "test_util.h"

namespace hrc {
namespace {

constexpr PerceptionMode kAllModes[] = {PerceptionMode::kOracle, PerceptionMode::kTracked,
                                        PerceptionMode::kSeed};

TEST(ObservationTest, TablesAddUpAndNamesAreUnique) {
  for (PerceptionMode mode : kAllModes) {
    int total = 0;
    std::set<std::string> names;
    for (const ObsField& f : ObservationTable(mode)) {
      total += f.size;
      EXPECT_TRUE(names.insert(f.name).second) << f.name;
      EXPECT_LT(f.lo, f.hi) << f.name;
    }
    EXPECT_EQ(total, ObsDim(mode));
  }
  // the layouts' widths follow from the cell: the robot (TCP 3, rail 1, a one-hot of the tools,
  // override 1), the description's observation rows, order progress; the human's fields; time
  // (elapsed, a one-hot of the last action, last duration, idle, halts) and SSM (2)
  const Cell& cell = *DefaultCell();
  int line = 0;
  for (const ObsRowDef& row : cell.observation()) line += static_cast<int>(row.values.size());
  const int shared = 5 + cell.num_tools() + line + 1 + 6 + cell.num_actions();
  // oracle: position 2, velocity 2, target zone and task one-hots, walking, separation,
  // dx_to_robot, task time left
  EXPECT_EQ(ObsDim(PerceptionMode::kOracle), shared + 8 + cell.num_zones() + cell.num_tasks());
  // tracked: measured position 2, velocity 2, age, dx_to_robot, the zone posterior, standing,
  // arrive, leave, the next-zone posterior, standing time
  EXPECT_EQ(ObsDim(PerceptionMode::kTracked), shared + 10 + 2 * cell.num_zones());
  EXPECT_EQ(ObsDim(PerceptionMode::kSeed), shared + 7 + cell.num_zones());
  for (PerceptionMode mode : kAllModes) EXPECT_EQ(ObsDim(mode), ObsDim(cell, mode));
  EXPECT_EQ(ObservationLayoutName(PerceptionMode::kOracle), "oracle");
  EXPECT_EQ(ObservationLayoutName(PerceptionMode::kTracked), "tracked");
  EXPECT_EQ(ObservationLayoutName(PerceptionMode::kSeed), "seed");
}

TEST(ObservationTest, SeedLayoutIsTheOracleLayoutWithoutTheTask) {
  // the oracle layout minus activity (one-hot over the cell's tasks) and task_time_left
  EXPECT_EQ(ObsDim(PerceptionMode::kSeed), ObsDim(PerceptionMode::kOracle) - kNumHumanTasks - 1);
  EXPECT_EQ(FieldOffset(PerceptionMode::kSeed, "activity"), -1);
  EXPECT_EQ(FieldOffset(PerceptionMode::kSeed, "task_time_left"), -1);
  for (const char* kept : {"position", "velocity", "target_zone", "walking", "separation",
                           "dx_to_robot", "feeder_level", "slow_distance"}) {
    EXPECT_GE(FieldOffset(PerceptionMode::kSeed, kept), 0) << kept;
  }
  // every seed field is the oracle field of that name, in the oracle's order
  const std::vector<ObsField>& oracle = ObservationTable(PerceptionMode::kOracle);
  size_t next = 0;
  for (const ObsField& f : ObservationTable(PerceptionMode::kSeed)) {
    while (next < oracle.size() && std::string(oracle[next].name) != f.name) ++next;
    ASSERT_LT(next, oracle.size()) << f.name << " is not an oracle field, or out of order";
    const ObsField& o = oracle[next];
    EXPECT_EQ(f.group, o.group) << f.name;
    EXPECT_EQ(f.size, o.size) << f.name;
    EXPECT_EQ(f.lo, o.lo) << f.name;
    EXPECT_EQ(f.hi, o.hi) << f.name;
    EXPECT_EQ(f.clipped, o.clipped) << f.name;
    EXPECT_EQ(f.doc, o.doc) << f.name;  // (the fills' values: the next test)
  }
}

TEST(ObservationTest, SeedFieldsHoldTheOracleValuesOfTheSameState) {
  // the perception mode does not change the episode: both environments run the same states
  Env seed(hrc_test::Cell(), hrc_test::DefaultPlanner(),
           hrc_test::MakeConfig({"perception.mode=seed"}));
  Env oracle(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  ResetResult rs = seed.Reset(4);
  ResetResult ro = oracle.Reset(4);
  ASSERT_EQ(rs.obs.size(), static_cast<size_t>(ObsDim(PerceptionMode::kSeed)));
  GreedyPolicy greedy;
  const int seed_dim = ObsDim(PerceptionMode::kSeed);
  const int oracle_dim = ObsDim(PerceptionMode::kOracle);
  std::vector<float> s_obs(seed_dim), o_obs(oracle_dim), o_same(oracle_dim);
  std::vector<double> s_raw(seed_dim), o_raw(oracle_dim);
  bool walked = false;
  // two environments in lock step (not RunEpisode, which runs one)
  for (int d = 0; d < 12 && !seed.done(); ++d) {
    seed.Observe(s_obs.data(), s_raw.data());
    oracle.Observe(o_obs.data(), o_raw.data());
    seed.ObserveOracle(o_same.data());
    EXPECT_EQ(o_same, o_obs) << "decision " << d;
    walked = walked || o_raw[FieldOffset(PerceptionMode::kOracle, "walking")] == 1;
    int k = 0;
    for (const ObsField& f : ObservationTable(PerceptionMode::kSeed)) {
      const int at = FieldOffset(PerceptionMode::kOracle, f.name);
      ASSERT_GE(at, 0) << f.name;
      for (int i = 0; i < f.size; ++i, ++k) {
        EXPECT_EQ(s_raw[k], o_raw[at + i]) << f.name << "[" << i << "], decision " << d;
        EXPECT_EQ(s_obs[k], o_obs[at + i]) << f.name << "[" << i << "], decision " << d;
      }
    }
    const int action = greedy.Act(seed, rs.obs, seed.action_mask());
    rs.obs = seed.Step(action).obs;
    oracle.Step(action);
  }
  EXPECT_TRUE(walked) << "the human never walked at a decision: a weak test";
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
  for (PerceptionMode mode : kAllModes) {
    std::string md = ObservationTableMarkdown(mode);
    size_t rows = 0;
    for (char c : md) rows += c == '\n';
    EXPECT_EQ(rows, ObservationTable(mode).size() + 2) << ObservationLayoutName(mode);
    EXPECT_NE(md.find("`speed_override`"), std::string::npos);
  }
  EXPECT_EQ(ObservationTableMarkdown(), ObservationTableMarkdown(PerceptionMode::kOracle));
  const std::string seed = ObservationTableMarkdown(PerceptionMode::kSeed);
  EXPECT_NE(seed.find("`target_zone`"), std::string::npos);
  EXPECT_EQ(seed.find("`activity`"), std::string::npos);
  EXPECT_EQ(seed.find("`task_time_left`"), std::string::npos);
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
  // perceived: exactly tracked mode's human and intent fields (oracle and seed read the twin)
  for (PerceptionMode mode : kAllModes) {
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
  for (const ObsField& f : ObservationTable(PerceptionMode::kSeed)) {
    EXPECT_FALSE(IsPerceived(PerceptionMode::kSeed, f)) << f.name;
  }
  // the line and perceived groups from a context without a twin, at their offsets
  const PerceptionMode mode = PerceptionMode::kTracked;
  const Process process{ProcessConfig{}};
  const int box_capacity = process.config().box_capacity;
  ProcessState line;
  Line(&line).feeder(kTypeA) = 3;
  Line(&line).feeder(kTypeB) = 7;
  Line(&line).fill(kRight) = box_capacity / 2;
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
  EXPECT_EQ(raw[FieldOffset(mode, "slot_fill") + 1], double(box_capacity / 2) / box_capacity);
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

TEST(ObservationTest, EveryFillWritesExactlyItsField) {
  // every field of every layout, filled alone into a buffer pre-set to a sentinel (twice, with
  // two sentinels, so a value that happens to equal one is still seen as written): a fill
  // writes every value of its field and nothing outside it, so a table that outgrows the width
  // its field declares (one action more than its one-hot is wide) is caught here
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  ResetResult r = env.Reset(2);
  GreedyPolicy greedy;
  env.Step(greedy.Act(env, r.obs, r.action_mask));  // a last action
  TrackerView view;
  IntentEstimate intent;
  ObsContext c = env.obs_context();
  c.tracker = &view;
  c.intent = &intent;
  constexpr int kPad = 16;
  constexpr double kSentinel[2] = {-1234.5, 9876.5};
  for (PerceptionMode mode : kAllModes) {
    c.mode = mode;
    const int dim = ObsDim(mode);
    int offset = 0;
    for (const ObsField& f : ObservationTable(mode)) {
      std::vector<double> raw[2];
      for (int s = 0; s < 2; ++s) {
        raw[s].assign(kPad + dim + kPad, kSentinel[s]);
        f.fill(c, raw[s].data() + kPad + offset);
      }
      for (int i = 0; i < kPad + dim + kPad; ++i) {
        const bool written = raw[0][i] != kSentinel[0] || raw[1][i] != kSentinel[1];
        const int at = i - kPad - offset;
        EXPECT_EQ(written, at >= 0 && at < f.size)
            << ObservationLayoutName(mode) << " " << f.name << " (" << f.size << " wide) at " << at;
      }
      offset += f.size;
    }
    EXPECT_EQ(offset, dim);
  }
  // the one-hot of the last action is as wide as the action table
  for (PerceptionMode mode : kAllModes) {
    for (const ObsField& f : ObservationTable(mode)) {
      if (std::string(f.name) == "last_action") {
        EXPECT_EQ(f.size, kNumActions);
      }
    }
  }
}

}  // namespace
}  // namespace hrc
