#include "hrc/twin/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "palletizing.h"
#include "test_util.h"

namespace hrc {
namespace {

class MotionTest : public hrc_test::MujocoTest {};

TEST_F(MotionTest, PlacePosesReachTheirWorkPoints) {
  auto planner = hrc_test::DefaultPlanner();
  const int stations = hrc_test::Cell()->cell().num_stations();
  ASSERT_EQ(static_cast<int>(hrc_test::Cell()->layout().place.size()), stations);
  for (int p = 0; p < stations; ++p) {
    double tcp[3];
    hrc_test::Cell()->Tcp(planner->At(p), tcp);
    const Point3& want = planner->PlacePoint(p);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(tcp[i], want[i], 1e-3) << "place " << p;
    hrc_test::Cell()->Tcp(planner->Above(p), tcp);
    EXPECT_NEAR(tcp[2], want[2] + RobotConfig{}.approach_height, 1e-3) << "place " << p;
  }
}

TEST_F(MotionTest, TrapezoidDurationMatchesHandComputation) {
  RobotConfig config;  // rail 1.0 m/s, 1.5 m/s^2
  auto planner = hrc_test::DefaultPlanner();
  JointVector a = planner->Home(-1.0), b = planner->Home(1.0);
  Segment seg = planner->Move(a, b, Primitive::kTransfer);
  // 2 m: accelerate 2/3 s to 1 m/s (1/3 m), cruise 4/3 m, decelerate: T = 2/1 + 1/1.5
  EXPECT_NEAR(seg.duration, 2.0 + 1.0 / 1.5, 1e-9);
  // short move: triangular, T = 2 sqrt(d / a)
  Segment tri = planner->Move(planner->Home(0), planner->Home(0.24), Primitive::kTransfer);
  EXPECT_NEAR(tri.duration, 2 * std::sqrt(0.24 / 1.5), 1e-9);
  (void)config;
}

TEST_F(MotionTest, ProfileRespectsLimitsAndEndpoints) {
  RobotConfig config;
  auto planner = hrc_test::DefaultPlanner();
  Segment seg =
      planner->Move(planner->Home(0), planner->Above(palletizing::StationIndex("feeder_A")),
                    Primitive::kTransfer);
  double s, sdot, prev_s = 0, prev_sdot = 0;
  const double dt = 1e-3;
  for (double t = 0; t <= seg.duration + dt; t += dt) {
    seg.Profile(t, &s, &sdot);
    EXPECT_GE(s, prev_s - 1e-12);
    for (int i = 0; i < kRobotDof; ++i) {
      double delta = std::abs(seg.q1[i] - seg.q0[i]);
      double vmax = i == 0 ? config.rail_vmax : config.joint_vmax;
      double amax = i == 0 ? config.rail_amax : config.joint_amax;
      EXPECT_LE(sdot * delta, vmax + 1e-9);
      EXPECT_LE(std::abs(sdot - prev_sdot) / dt * delta, amax * 1.01 + 1e-6);
    }
    prev_s = s;
    prev_sdot = sdot;
  }
  seg.Profile(seg.duration, &s, &sdot);
  EXPECT_DOUBLE_EQ(s, 1);
  EXPECT_DOUBLE_EQ(sdot, 0);
}

TEST_F(MotionTest, PiecePlanVisitsFeederThenBoxAndReturnsHome) {
  auto planner = hrc_test::DefaultPlanner();
  Process process{ProcessConfig{}};
  const int variant = process.Variant(process.Initial(), kPieceBToBoxR);
  MotionPlan plan = planner->Plan(kPieceBToBoxR, variant, 0);
  ASSERT_FALSE(plan.segments.empty());
  int pick = -1, place = -1;
  double total = 0;
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    const Segment& s = plan.segments[i];
    // the dwells that end the action's visits: the pick at feeder B, the place into box R
    if (s.visit >= 0) {
      EXPECT_EQ(s.variant, variant);
    }
    if (s.visit == 0) {
      pick = i;
      EXPECT_EQ(s.place, palletizing::StationIndex("feeder_B"));
    }
    if (s.visit == 1) {
      place = i;
      EXPECT_EQ(s.place, palletizing::StationIndex("slot_R_piece"));
    }
    if (i > 0) {
      EXPECT_EQ(s.q0, plan.segments[i - 1].q1) << "segments must chain";
    }
    total += s.duration;
  }
  EXPECT_GE(pick, 0);
  EXPECT_GT(place, pick);
  EXPECT_EQ(plan.segments.back().q1, planner->Home(0.35));
  EXPECT_NEAR(plan.duration, total, 1e-9);
  EXPECT_GT(plan.duration, 3.0);
  EXPECT_LT(plan.duration, 20.0);
}

TEST_F(MotionTest, UnreachablePlaceIsReported) {
  // the default cell with an upper arm 0.3 m long cannot reach the feeders
  std::string xml = DefaultCellXml();
  auto replace = [&](const std::string& from, const std::string& to) {
    size_t at = xml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    xml.replace(at, from.size(), to);
  };
  replace("fromto=\"0 0 0 0 0 0.613\"", "fromto=\"0 0 0 0 0 0.3\"");
  replace("pos=\"0 -0.137 0.613\"", "pos=\"0 -0.137 0.3\"");
  std::string path = testing::TempDir() + "/short_arm.xml";
  std::ofstream(path) << xml;
  auto cell = CellModel::Load(path);
  try {
    Planner planner(cell, RobotConfig{});
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot reach"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hrc
