// gnuplot plots: PNGs are written, bad inputs are named.
#include "hrc/render/plot.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace hrc {
namespace {

std::string Temp(const std::string& name) { return testing::TempDir() + "/" + name; }

// returns whether `path` is a PNG of `width` x `height`
bool IsPng(const std::string& path, int width, int height) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[24] = {};
  in.read(reinterpret_cast<char*>(h), sizeof h);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(sig, sig + 8, h)) return false;
  int w = h[16] << 24 | h[17] << 16 | h[18] << 8 | h[19];
  int ht = h[20] << 24 | h[21] << 16 | h[22] << 8 | h[23];
  return w == width && ht == height;
}

std::string Metrics(const std::string& name, bool with_halts = true) {
  std::string path = Temp(name);
  std::ofstream out(path);
  out << "update,timesteps,ep_reward_mean,ep_length_mean," << (with_halts ? "ep_halts_mean," : "")
      << "ep_cycle_time_min_mean\n";
  for (int i = 1; i <= 20; ++i) {
    out << i << "," << i * 1000 << "," << -50 + 2 * i << "," << 300 - 5 * i << ","
        << (with_halts ? std::to_string(10 - 0.4 * i) + "," : "") << 60 - i << "\n";
  }
  return path;
}

TEST(PlotTest, GnuplotIsInstalled) { EXPECT_TRUE(GnuplotAvailable()); }

TEST(PlotTest, LearningCurvesOfTwoRuns) {
  std::string png = Temp("curves.png");
  PlotLearningCurves({{"a", Metrics("a.csv")}, {"b", Metrics("b.csv")}}, png, "test");
  EXPECT_TRUE(IsPng(png, 1200, 800));
}

TEST(PlotTest, MissingColumnIsNamed) {
  std::string csv = Metrics("nohalts.csv", false);
  try {
    PlotLearningCurves({{"a", csv}}, Temp("x.png"), "test");
    ADD_FAILURE() << "accepted";
  } catch (const PlotError& e) {
    EXPECT_EQ(std::string(e.what()), csv + ": no column 'ep_halts_mean'");
  }
  EXPECT_THROW(PlotLearningCurves({{"a", "/nonexistent.csv"}}, Temp("x.png"), "t"), PlotError);
}

TEST(PlotTest, TimelineWithHalts) {
  Timeline tl;
  tl.protective_distance = 0.84;
  tl.slow_distance = 1.19;
  for (int i = 0; i < 600; ++i) {
    TimelineSample s;
    s.t = 0.1 * i;
    s.action = (i / 50) % kNumActions;
    s.human_task = (i / 70) % kNumHumanTasks;
    s.human_walking = i % 70 < 20;
    s.separation = 0.5 + (i % 100) / 40.0;
    s.speed_override = s.separation < 0.84 ? 0 : 1;
    s.halts = i / 100;
    tl.samples.push_back(s);
  }
  std::string png = Temp("timeline.png");
  PlotTimeline(tl, png, "timeline");
  EXPECT_TRUE(IsPng(png, 1400, 900));
  EXPECT_THROW(PlotTimeline(Timeline{}, Temp("empty.png"), "t"), PlotError);
}

TEST(PlotTest, TradeoffWithParetoFront) {
  std::vector<TradeoffPoint> points = {
      {"greedy", "v_human=1.2", 25, 0.5, 12, 1.5, false},
      {"greedy", "v_human=1.6", 26, 0.5, 16, 1.5, false},
      {"proactive-rule", "v_human=1.2", 30, 0.8, 5, 1, true},
      {"proactive-rule", "v_human=1.6", 32, 0.8, 6, 1, false},
  };
  std::string png = Temp("tradeoff.png");
  PlotTradeoff(points, png, "trade-off");
  EXPECT_TRUE(IsPng(png, 1100, 750));
}

TEST(PlotTest, MissingOutputFolderIsNamed) {
  try {
    PlotLearningCurves({{"a", Metrics("c.csv")}}, "/nonexistent/dir/x.png", "t");
    ADD_FAILURE() << "accepted";
  } catch (const PlotError& e) {
    EXPECT_NE(std::string(e.what()).find("folder /nonexistent/dir does not exist"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace hrc
