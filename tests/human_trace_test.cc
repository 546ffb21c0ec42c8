#include "hrc/twin/human_trace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "hrc/base/config.h"
#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/env/policy.h"
#include "hrc/render/timeline.h"
#include "hrc/twin/twin.h"
#include "test_util.h"

namespace hrc {
namespace {

const CellLayout& Layout() { return hrc_test::Cell()->layout(); }

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string LoadError(const std::string& text) {
  const std::string path = Write("bad_trace.csv", text);
  try {
    HumanTrace::Load(path, Layout(), hrc_test::Cell()->cell());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// desk -> feeder A (walk 0..4 s), work there labelled "restock A" until 10 s, then desk work
std::string RestockTrace() {
  const Point2 desk = Layout().zone[kZoneDesk], feeder = Layout().zone[kZoneFeederA];
  char text[512];
  std::snprintf(text, sizeof text,
                "# a hand-made trace\nt,x,y,task\n0,%g,%g,restock A\n4,%g,%g,restock A\n"
                "10,%g,%g,restock A\n10.1,%g,%g,desk work\n",
                desk[0], desk[1], feeder[0], feeder[1], feeder[0], feeder[1], feeder[0], feeder[1]);
  return text;
}

TEST(HumanTraceTest, SamplesInterpolateAndKnowTheNextStop) {
  auto trace =
      HumanTrace::Load(Write("restock.csv", RestockTrace()), Layout(), hrc_test::Cell()->cell());
  ASSERT_EQ(trace->size(), 4u);
  const Point2 desk = Layout().zone[kZoneDesk], feeder = Layout().zone[kZoneFeederA];
  long cursor = 0;
  TraceSample s = trace->At(2, &cursor);
  EXPECT_NEAR(s.position[0], 0.5 * (desk[0] + feeder[0]), 1e-12);
  EXPECT_NEAR(s.velocity[0], (feeder[0] - desk[0]) / 4, 1e-12);
  EXPECT_TRUE(s.walking);
  EXPECT_EQ(s.task, kRestockA);
  EXPECT_EQ(s.next_zone, kZoneFeederA);  // where the walk ends
  EXPECT_NEAR(s.task_left_s, 8.1, 1e-12);
  s = trace->At(7, &cursor);
  EXPECT_FALSE(s.walking);
  EXPECT_EQ(s.next_zone, kZoneFeederA);
  // past the end: standing at the last point
  s = trace->At(100, &cursor);
  EXPECT_EQ(s.position, feeder);
  EXPECT_EQ(s.task, kDeskWork);
  EXPECT_FALSE(s.walking);
}

TEST(HumanTraceTest, BadTracesNameFileLineAndProblem) {
  std::string m = LoadError("t,x\n0,1\n");
  EXPECT_NE(m.find("bad_trace.csv:1: missing column 'y'"), std::string::npos) << m;
  m = LoadError("t,x,y\n0,0,-1\n1,0.5,-1\n0.5,1,-1\n");
  EXPECT_NE(m.find("bad_trace.csv:4: t 0.5 is not after the previous row's 1"), std::string::npos)
      << m;
  m = LoadError("t,x,y\n0,0,-1\n1,nan,-1\n");
  EXPECT_NE(m.find(":3: x is not a finite number ('nan')"), std::string::npos) << m;
  m = LoadError("t,x,y\n0,0,-1\n1,40,-1\n");
  EXPECT_NE(m.find(":3: position (40, -1) is outside the floor"), std::string::npos) << m;
  m = LoadError("t,x,y,task\n0,0,-1,juggling\n");
  EXPECT_NE(m.find(":2: unknown task 'juggling'"), std::string::npos) << m;
  m = LoadError("t,x,y\n0,0\n");
  EXPECT_NE(m.find(":2: 2 values, the header names 3"), std::string::npos) << m;
  m = LoadError("t,x,y\n-5,0,-1\n");
  EXPECT_NE(m.find(":2: t -5 is negative"), std::string::npos) << m;
  m = LoadError("");
  EXPECT_NE(m.find("empty trace"), std::string::npos) << m;
  // a missing file is named too
  try {
    HumanTrace::Load(::testing::TempDir() + "/no_such_trace.csv", Layout(),
                     hrc_test::Cell()->cell());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_trace.csv"), std::string::npos) << e.what();
  }
  // the config needs a file for source trace
  try {
    LoadConfig("", {"human.source=trace"});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'human.trace' must name a CSV file"), std::string::npos);
  }
}

TEST(HumanTraceTest, TimesAndSpeedsAreBounded) {
  // t: at most the longest episode (env.time_limit_min at most 600 min)
  std::string m = LoadError("t,x,y\n0,0,-1\n1e308,0,-1\n");
  EXPECT_NE(m.find("bad_trace.csv:3: t 1e+308 is not in [0, 36000] s (after the longest episode, "
                   "env.time_limit_min at most 600)"),
            std::string::npos)
      << m;
  EXPECT_EQ(LoadError("t,x,y\n0,0,-1\n36000,0,-1\n"), "");
  // between two rows: at most a sprinter's 12.5 m/s (5 m in 0.2 s is 25 m/s)
  m = LoadError("t,x,y\n0,0,-1\n0.2,5,-1\n");
  EXPECT_NE(m.find("bad_trace.csv:3: the human moves at 25 m/s from the previous row's (0, -1); "
                   "not in [0, 12.5] m/s (faster than any human has run)"),
            std::string::npos)
      << m;
  EXPECT_EQ(LoadError("t,x,y\n0,0,-1\n0.4,5,-1\n"), "");  // 12.5 m/s
  // two rows a hair apart in time: an infinite speed is refused too
  m = LoadError("t,x,y\n0,0,-1\n1e-300,1,-1\n");
  EXPECT_NE(m.find("not in [0, 12.5] m/s"), std::string::npos) << m;
}

TEST(HumanTraceTest, ANulByteKeepsTheErrorLineWhole) {
  // a NUL byte in a value: the line names the whole value, escaped, and the rule
  std::string m = LoadError(std::string("t,x,y\n0,0,-1\n1,0.5\0junk,-1\n", 27));
  EXPECT_EQ(m.find('\0'), std::string::npos);
  EXPECT_NE(m.find(":3: x is not a finite number ('0.5\\x00junk')"), std::string::npos) << m;
  m = LoadError(std::string("t,x,y,task\n0,0,-1,desk\0work\n", 28));
  EXPECT_NE(m.find(":2: unknown task 'desk\\x00work' (one of: "), std::string::npos) << m;
  EXPECT_NE(m.find(", or empty)"), std::string::npos) << m;
  m = LoadError(std::string("t,x\0,y\n", 7));
  EXPECT_NE(m.find(":1: unknown column 'x\\x00' (expected t, x, y and optionally task)"),
            std::string::npos)
      << m;
}

TEST(HumanTraceTest, TwinReplaysTheTraceAndAppliesItsTasks) {
  const std::string path = Write("restock_twin.csv", RestockTrace());
  const Config config = hrc_test::MakeConfig(
      {"human.source=trace", "human.trace=" + path, "process.feeder_initial=5"});
  Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  twin.Reset(1);
  auto trace = HumanTrace::Load(path, Layout(), hrc_test::Cell()->cell());
  long cursor = 0;
  EXPECT_EQ(Line(twin.state()).feeder(kTypeA), 5);
  for (int i = 0; i < 600; ++i) {  // 12 s
    twin.Tick();
    const TraceSample s = trace->At(twin.time(), &cursor);
    ASSERT_NEAR(twin.human().position[0], s.position[0], 1e-9) << twin.time();
    ASSERT_NEAR(twin.human().position[1], s.position[1], 1e-9) << twin.time();
    if (twin.time() < 10) {
      ASSERT_EQ(Line(twin.state()).feeder(kTypeA), 5) << twin.time();
      ASSERT_EQ(twin.human().task, kRestockA);
    }
  }
  // the labelled restock ended at feeder A: the feeder is full again
  EXPECT_EQ(Line(twin.state()).feeder(kTypeA), 12);
  EXPECT_EQ(twin.human().task, kDeskWork);
  // the same trace elsewhere than feeder A does nothing to the line
  char text[256];
  std::snprintf(text, sizeof text, "t,x,y,task\n0,0,-2,restock A\n5,0,-2,restock A\n5.1,0,-2,\n");
  const Config off =
      hrc_test::MakeConfig({"human.source=trace", "human.trace=" + Write("restock_off.csv", text),
                            "process.feeder_initial=5"});
  Twin elsewhere(hrc_test::Cell(), hrc_test::DefaultPlanner(), off);
  elsewhere.Reset(1);
  for (int i = 0; i < 400; ++i) elsewhere.Tick();
  EXPECT_EQ(Line(elsewhere.state()).feeder(kTypeA), 5);
}

TEST(HumanTraceTest, ReplayOfATickByTickRecordingIsTheSameEpisode) {
  // record the FSM human of one episode at every control tick, then replay it: the robot (greedy,
  // which reacts to the line and the human) makes the same episode, halt for halt
  const std::vector<std::string> base = {"env.time_limit_min=6"};
  auto run = [&](const std::vector<std::string>& extra, std::string* trace_csv) {
    std::vector<std::string> overrides = base;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig(overrides));
    TimelineRecorder recorder(0.02);
    env.on_tick = [&](const Twin& twin) { recorder.Record(twin); };
    GreedyPolicy policy;
    const EpisodeStats stats = RunEpisode(&env, &policy, 7).stats;
    if (trace_csv) *trace_csv = HumanTraceCsv(recorder.timeline());
    return stats;
  };
  std::string csv;
  const EpisodeStats fsm = run({}, &csv);
  const std::string path = Write("recorded.csv", csv);
  const EpisodeStats replay = run({"human.source=trace", "human.trace=" + path}, nullptr);
  EXPECT_GT(fsm.halts, 0);
  EXPECT_EQ(replay.halts, fsm.halts);
  EXPECT_EQ(replay.waits, fsm.waits);
  EXPECT_EQ(replay.decisions, fsm.decisions);
  EXPECT_NEAR(replay.halted_s, fsm.halted_s, 1e-6);
  EXPECT_NEAR(replay.min_separation_m, fsm.min_separation_m, 1e-4);
}

}  // namespace
}  // namespace hrc
