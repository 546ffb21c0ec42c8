// Episode timelines: sampling interval, halts recorded, CSV layout.
#include "hrc/render/timeline.h"

#include <gtest/gtest.h>

#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/env/policy.h"
#include "test_util.h"

namespace hrc {
namespace {

class TimelineTest : public hrc_test::MujocoTest {};

// an empty timeline with the palletizing cell's legends (as TimelineRecorder fills them)
Timeline Named() {
  Timeline tl;
  for (const ActionDef& a : DefaultCell()->actions()) tl.actions.push_back(a.name);
  for (const TaskDef& t : DefaultCell()->tasks()) tl.tasks.push_back(t.name);
  return tl;
}

TEST_F(TimelineTest, SamplesEveryIntervalAndAtHalts) {
  Config config = hrc_test::MakeConfig();
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  TimelineRecorder recorder(0.5);
  env.on_tick = [&](const Twin& twin) { recorder.Record(twin); };
  GreedyPolicy greedy;
  EpisodeStats stats = RunEpisode(&env, &greedy, 1000).stats;
  const Timeline& tl = recorder.timeline();
  ASSERT_GT(stats.halts, 0) << "the greedy episode should halt at least once";
  EXPECT_DOUBLE_EQ(tl.protective_distance, env.twin().ssm().ProtectiveDistance());
  EXPECT_DOUBLE_EQ(tl.slow_distance, env.twin().ssm().SlowDistance());
  EXPECT_EQ(tl.actions, Named().actions);  // the legends: the twin's cell's names
  EXPECT_EQ(tl.tasks, Named().tasks);
  // one sample per 0.5 s (ticks are 20 ms) plus one per halt at most
  double expected = stats.sim_s / 0.5;
  EXPECT_GE(tl.samples.size(), expected - 2);
  EXPECT_LE(tl.samples.size(), expected + 2 + stats.halts);
  EXPECT_EQ(tl.samples.back().halts, stats.halts);
  // every halt shows as a sample with override 0 where the count goes up
  int seen = 0;
  for (size_t i = 1; i < tl.samples.size(); ++i) {
    EXPECT_GE(tl.samples[i].t, tl.samples[i - 1].t);
    if (tl.samples[i].halts > tl.samples[i - 1].halts) {
      ++seen;
      EXPECT_EQ(tl.samples[i].speed_override, 0);
    }
  }
  EXPECT_EQ(seen + tl.samples[0].halts, stats.halts);
}

TEST_F(TimelineTest, HumanTraceCsvIsATraceTheHumanCanReplay) {
  Timeline tl = Named();
  tl.samples.push_back({0.0, kWait, kRestockA, true, 1, 3, 0, 2.6, -1.65});
  tl.samples.push_back({0.1, kWait, kRestockA, true, 1, 3, 0, 2.5, -1.65});
  tl.samples.push_back({0.1, kWait, kRestockA, true, 0, 3, 1, 2.5, -1.65});  // a halt's extra
  EXPECT_EQ(HumanTraceCsv(tl),
            "t,x,y,task\n0.000,2.600000,-1.650000,restock A\n0.100,2.500000,-1.650000,restock A\n");
}

TEST_F(TimelineTest, CsvHasHeaderAndNamedActions) {
  Timeline tl = Named();
  tl.samples.push_back({0.02, kPieceAToBoxL, kRestockA, true, 0.5, 1.25, 0});
  tl.samples.push_back({0.5, kWait, kDeskWork, false, 1, 3, 1});
  EXPECT_EQ(TimelineCsv(tl),
            "t_s,action,human_task,human_walking,speed_override,separation_m,halts\n"
            "0.020,A->L,restock A,1,0.5000,1.2500,0\n"
            "0.500,wait,desk work,0,1.0000,3.0000,1\n");
}

}  // namespace
}  // namespace hrc
