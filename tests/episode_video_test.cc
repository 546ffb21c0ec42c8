// Rendering an episode: the outcome is the same as without rendering; frames and overlay.
#include "hrc/render/episode_video.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "hrc/eval/eval.h"
#include "hrc/learner/registry.h"
#include "test_util.h"

namespace hrc {
namespace {

class EpisodeVideoTest : public hrc_test::MujocoTest {};

void ExpectSameStats(const EpisodeStats& a, const EpisodeStats& b) {
  EXPECT_EQ(a.sim_s, b.sim_s);
  EXPECT_EQ(a.halts, b.halts);
  EXPECT_EQ(a.halted_s, b.halted_s);
  EXPECT_EQ(a.slowed_s, b.slowed_s);
  EXPECT_EQ(a.min_separation_m, b.min_separation_m);
  EXPECT_EQ(a.waits, b.waits);
  EXPECT_EQ(a.tool_changes, b.tool_changes);
  EXPECT_EQ(a.decisions, b.decisions);
  EXPECT_EQ(a.episode_return, b.episode_return);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.physics_steps, b.physics_steps);
}

// the episode rendered into a video has exactly the statistics of the same seed evaluated
// without any renderer, in both fidelity modes
TEST_F(EpisodeVideoTest, RenderingDoesNotChangeTheOutcome) {
  for (const char* physics : {"kinematic", "dynamic"}) {
    Config config = hrc_test::MakeConfig({std::string("env.physics=") + physics});
    EvalResult plain =
        Evaluate(config, "greedy", ResolvePolicy("greedy", hrc_test::MakeConfig()), 1, 1000, 1);
    EpisodeVideoOptions o;
    o.render = config.render;
    o.render.width = 64;
    o.render.height = 48;
    o.render.speed = 300;  // a frame per 10 simulated seconds
    o.video_path = testing::TempDir() + "/episode_" + physics + ".mp4";
    auto policy = ResolvePolicy("greedy", hrc_test::MakeConfig())();
    EpisodeVideoResult r = RenderEpisode(config, "greedy", policy.get(), 1000, o);
    SCOPED_TRACE(physics);
    ExpectSameStats(r.stats, plain.episodes[0]);
    EXPECT_NEAR(r.frames, r.stats.sim_s / 10, 2.0);
    EXPECT_TRUE(std::filesystem::exists(o.video_path));
    EXPECT_GT(r.render_s, 0);
  }
}

TEST_F(EpisodeVideoTest, MaxSecondsCutsTheVideoNotTheEpisode) {
  Config config = hrc_test::MakeConfig();
  EpisodeVideoOptions o;
  o.render = config.render;
  o.render.width = 32;
  o.render.height = 32;
  o.render.fps = 10;
  o.render.max_seconds = 6;  // 60 frames at 1x
  auto policy = ResolvePolicy("greedy", hrc_test::MakeConfig())();
  EpisodeVideoResult r = RenderEpisode(config, "greedy", policy.get(), 1000, o);
  EXPECT_EQ(r.frames, 60);
  EXPECT_TRUE(r.stats.success);
  EXPECT_GT(r.stats.sim_s, 600);
  EXPECT_NEAR(r.timeline.samples.back().t, r.stats.sim_s, 0.2);
}

TEST_F(EpisodeVideoTest, OverlayAndZonesFollowTheTwin) {
  Config config = hrc_test::MakeConfig();
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  env.Reset(7);
  FrameDecor d = DecorateFrame(env.twin(), "greedy");
  std::map<std::string, std::string> overlay;
  for (const OverlayLine& l : d.overlay) overlay[l.label] = l.value;
  EXPECT_EQ(overlay["time"], "00:00.0");
  EXPECT_EQ(overlay["policy"], "greedy");
  EXPECT_EQ(overlay["action"], "wait");
  EXPECT_EQ(overlay["halts"], "0");
  EXPECT_EQ(overlay["speed override"], "1.00");
  // the clock rolls over to the next minute when the seconds round up
  while (env.twin().time() < 59.96) env.mutable_twin().Tick();
  std::map<std::string, std::string> later;
  for (const OverlayLine& l : DecorateFrame(env.twin(), "greedy").overlay) later[l.label] = l.value;
  EXPECT_EQ(later["time"], "01:00.0");
  // two outlines around the human: S_p and the slowing distance
  ASSERT_EQ(d.geoms.size() % 2, 0u);
  ASSERT_GT(d.geoms.size(), 8u);
  const auto& h = env.twin().human().position;
  double far_inner = 0, far_outer = 0;
  for (size_t i = 0; i < d.geoms.size(); ++i) {
    double dx = d.geoms[i].pos[0] - h[0], dy = d.geoms[i].pos[1] - h[1];
    double r = std::sqrt(dx * dx + dy * dy);
    (i < d.geoms.size() / 2 ? far_inner : far_outer) =
        std::max(i < d.geoms.size() / 2 ? far_inner : far_outer, r);
  }
  const Ssm& ssm = env.twin().ssm();
  double corner = std::hypot(env.twin().cell().layout().human_half[0],
                             env.twin().cell().layout().human_half[1]);
  EXPECT_NEAR(far_inner, ssm.ProtectiveDistance() + corner, 0.02);
  EXPECT_NEAR(far_outer, ssm.SlowDistance() + corner, 0.02);
  // the robot is far from the human at the start: the zones are drawn green (free)
  EXPECT_GT(d.geoms[0].rgba[1], d.geoms[0].rgba[0]);
}

TEST_F(EpisodeVideoTest, TrackedFramesShowTheFiltersBeliefNextToTheTrueTarget) {
  Config config = hrc_test::MakeConfig({"perception.mode=tracked"});
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  env.Reset(7);
  const FrameDecor plain = DecorateFrame(env.twin(), "greedy");
  IntentEstimate e;
  e.belief.fill(0.0);
  e.belief[kZoneSlotL] = 0.7;
  e.belief[kZoneFeederA] = 0.2;
  e.belief[kZoneDesk] = 0.1;
  e.leave_s = 12.34;
  const FrameDecor d = DecorateFrame(env.twin(), "greedy", &e);
  std::map<std::string, std::string> overlay;
  for (const OverlayLine& l : d.overlay) overlay[l.label] = l.value;
  EXPECT_EQ(overlay["belief (filter)"], "slot L 0.70, feeder A 0.20");
  EXPECT_EQ(overlay["true target"], env.cell().zones()[env.twin().human().target_zone()].label);
  EXPECT_EQ(overlay["expected to leave in"], "12.3 s");
  // a bar per zone as tall as its posterior, and a disc under the true target's
  ASSERT_EQ(d.geoms.size(), plain.geoms.size() + kNumHumanZones + 1);
  const CellLayout& layout = env.twin().cell().layout();
  size_t g = plain.geoms.size();
  for (int z = 0; z < kNumHumanZones; ++z, ++g) {
    EXPECT_NEAR(d.geoms[g].pos[0], layout.zone[z][0], 1e-6);
    EXPECT_NEAR(d.geoms[g].size[2] * 2, 0.02 + 0.8 * e.belief[z], 1e-6) << z;
    if (z == env.twin().human().target_zone()) ++g;  // the disc
  }
}

}  // namespace
}  // namespace hrc
