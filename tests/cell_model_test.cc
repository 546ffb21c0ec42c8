#include "hrc/twin/cell_model.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "hrc/render/scene.h"
#include "hrc/twin/human.h"
#include "hrc/twin/motion.h"
#include "hrc/twin/twin.h"
#include "palletizing.h"
#include "test_util.h"

namespace hrc {
namespace {

std::string LoadError(const std::string& path) {
  try {
    CellModel::Load(path);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

class CellModelTest : public hrc_test::MujocoTest {};

TEST_F(CellModelTest, EmbeddedCellLoadsWithSevenRobotDof) {
  auto cell = hrc_test::Cell();
  EXPECT_EQ(cell->model()->nv, kRobotDof);
  EXPECT_EQ(cell->model()->nu, kRobotDof);
  EXPECT_EQ(cell->robot_geoms.size(), 8u);
}

TEST_F(CellModelTest, FileOnDiskMatchesEmbedded) {
  auto cell = CellModel::Load(HRC_SOURCE_DIR "/mjcf/cell.xml");
  EXPECT_EQ(cell->model()->ngeom, hrc_test::Cell()->model()->ngeom);
}

TEST_F(CellModelTest, MissingFileIsNamed) {
  std::string m = LoadError("/nonexistent/cell.xml");
  EXPECT_NE(m.find("/nonexistent/cell.xml: cannot read MJCF file"), std::string::npos) << m;
}

TEST_F(CellModelTest, MalformedXmlIsReported) {
  std::string path = WriteTemp("bad_cell.xml", "<mujoco><worldbody><body></mujoco>");
  std::string m = LoadError(path);
  EXPECT_NE(m.find(path + ": malformed MJCF"), std::string::npos) << m;
}

TEST_F(CellModelTest, ModelWithoutRobotIsRejected) {
  std::string path = WriteTemp("no_robot.xml", R"(
<mujoco>
  <worldbody>
    <body name="carriage"><joint name="rail" type="slide"/><geom size="0.1"/></body>
  </worldbody>
</mujoco>)");
  std::string m = LoadError(path);
  EXPECT_NE(m.find(path + ": MJCF lacks the actuator 'rail' that the twin needs"),
            std::string::npos)
      << m;
}

TEST_F(CellModelTest, PhysicsOptionsAreValidated) {
  const std::string xml = DefaultCellXml();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string text = xml;
    text.replace(text.find(from), from.size(), to);
    return WriteTemp("options.xml", text);
  };
  for (const char* dt : {"0", "-0.004", "0.5", "1e-9", "0.011"}) {
    std::string path = with("timestep=\"0.004\"", std::string("timestep=\"") + dt + "\"");
    std::string m = LoadError(path);
    EXPECT_NE(m.find(path + ": option timestep="), std::string::npos) << m;
    EXPECT_NE(m.find("is outside [0.0005, 0.01] s"), std::string::npos) << m;
  }
  std::string path = with("integrator=\"Euler\"", "integrator=\"RK4\"");
  EXPECT_EQ(LoadError(path), path +
                                 ": option integrator must be Euler or implicit (the "
                                 "integrators the dynamic mode is verified with), got RK4");
  for (const char* ok : {"timestep=\"0.0005\"", "timestep=\"0.01\"", "integrator=\"implicit\""}) {
    std::string from =
        std::string(ok).find("timestep") == 0 ? "timestep=\"0.004\"" : "integrator=\"Euler\"";
    EXPECT_EQ(LoadError(with(from, ok)), "") << ok;
  }
}

TEST_F(CellModelTest, IkReachesTargetWithToolDown) {
  auto cell = hrc_test::Cell();
  JointVector seed = hrc_test::DefaultPlanner()->Home(0.3);
  JointVector q;
  const double target[3] = {0.3, -0.1, 0.95};
  double err = cell->SolveIk(target, 0.3, seed, &q);
  EXPECT_LT(err, 1e-6);
  double tcp[3];
  cell->Tcp(q, tcp);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(tcp[i], target[i], 1e-5);
}

// the default cell's XML with `from` replaced by `to` (which must occur once)
std::string EditedCell(const std::string& from, const std::string& to) {
  std::string xml = DefaultCellXml();
  size_t at = xml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) xml.replace(at, from.size(), to);
  return xml;
}

TEST_F(CellModelTest, LayoutIsReadFromTheSites) {
  const CellLayout& layout = hrc_test::Cell()->layout();
  // the default cell's stations (the values the twin was calibrated with)
  using palletizing::StationIndex;
  ASSERT_EQ(static_cast<int>(layout.place.size()), DefaultCell()->num_stations());
  ASSERT_EQ(static_cast<int>(layout.zone.size()), kNumHumanZones);
  EXPECT_EQ(layout.place[StationIndex("feeder_B")], (Point3{1.0, -0.32, 0.85}));
  EXPECT_EQ(layout.place[StationIndex("crate_A")], (Point3{-1.7, 0.0, 1.06}));
  EXPECT_EQ(layout.place[StationIndex("rack_crate")], (Point3{0.15, 1.25, 1.12}));
  EXPECT_EQ(layout.zone[kZoneShelf], (Point2{0.0, -2.85}));
  EXPECT_EQ(layout.zone[kZoneDesk], (Point2{2.6, -1.65}));
  EXPECT_EQ(layout.robot_home, (Point3{0.0, 0.5, 1.3}));
  EXPECT_EQ(layout.rail_min, -1.7);
  EXPECT_EQ(layout.rail_max, 1.7);
  EXPECT_EQ(layout.rail_y, 0.75);
  EXPECT_EQ(layout.human_half, (Point3{0.25, 0.2, 0.9}));
}

TEST_F(CellModelTest, MovedStationMovesRobotHumanSsmAndScene) {
  // feeder B (its body: geoms, pieces, robot and human work points) 0.4 m further out
  const std::string path =
      WriteTemp("moved_feeder.xml", EditedCell("<body name=\"feeder_b\" pos=\"1.0 0 0\">",
                                               "<body name=\"feeder_b\" pos=\"1.4 0 0\">"));
  auto moved = CellModel::Load(path);
  auto base = hrc_test::Cell();
  EXPECT_DOUBLE_EQ(moved->layout().place[palletizing::StationIndex("feeder_B")][0], 1.4);
  EXPECT_DOUBLE_EQ(moved->layout().zone[kZoneFeederB][0], 1.4);
  // the robot: a piece of B takes longer, a piece of A does not change
  Planner near(base, RobotConfig{}), far(moved, RobotConfig{});
  const Process initial(ProcessConfig{});
  ProcessState s = initial.Initial();
  const int b = initial.Variant(s, kPieceBToBoxR), a = initial.Variant(s, kPieceAToBoxL);
  const double b_near = near.Plan(kPieceBToBoxR, b, 0).duration;
  const double b_far = far.Plan(kPieceBToBoxR, b, 0).duration;
  EXPECT_GT(b_far, b_near + 0.2);
  EXPECT_NEAR(far.Plan(kPieceAToBoxL, a, 0).duration, near.Plan(kPieceAToBoxL, a, 0).duration,
              1e-6);
  // the human: restocking B is a longer walk
  Config config = hrc_test::MakeConfig();
  Process process(config.process);
  Human h_near(config.human, process, base->layout()),
      h_far(config.human, process, moved->layout());
  HumanState h;
  h_near.Reset(s, 1, &h);
  h.task = kRestockB;
  h.legs = {HumanLeg{kZoneShelf, 4}, HumanLeg{kZoneFeederB, 8}};
  h.num_legs = 2;
  EXPECT_GT(h_far.TaskTimeLeft(h), h_near.TaskTimeLeft(h) + 0.1);
  // the SSM: the human at the moved feeder is where the separation is measured from
  Twin twin(moved, std::make_shared<const Planner>(moved, config.robot), config);
  twin.Reset(1);
  twin.HoldHuman(kZoneFeederB, 60);
  EXPECT_DOUBLE_EQ(twin.HumanBox().center[0], 1.4);
  // the scene: the feeder's pieces are drawn at the new place
  SceneView view(*moved);
  view.Update(twin);
  const int piece = mj_name2id(moved->model(), mjOBJ_GEOM, "feeder_b_p0");
  ASSERT_GE(piece, 0);
  EXPECT_NEAR(view.data()->geom_xpos[3 * piece], 1.4 - 0.09, 1e-9);
}

TEST_F(CellModelTest, MissingSiteIsNamed) {
  const std::string path = WriteTemp(
      "no_feeder_site.xml", EditedCell("<site name=\"robot_feeder_b\" pos=\"0 -0.32 0.85\"/>", ""));
  // a site the cell description's station names: the description's row and the MJCF are named
  std::string m;
  try {
    CellModel::Load(path);
  } catch (const CellError& e) {
    m = e.what();
  }
  EXPECT_NE(m.find("station 'feeder_B': site 'robot_feeder_b' is not in " + path),
            std::string::npos)
      << m;
}

TEST_F(CellModelTest, RobotKinematicsEqualsMujocoBitForBit) {
  auto cell = hrc_test::Cell();
  const mjModel* m = cell->model();
  mjData* full = mj_makeData(m);
  mjData* robot = mj_makeData(m);
  mj_forward(m, robot);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    for (int i = 0; i < kRobotDof; ++i) {
      const double q = i == 0 ? angle(rng) / 2 : angle(rng);
      full->qpos[cell->qpos_adr[i]] = robot->qpos[cell->qpos_adr[i]] = q;
    }
    mj_kinematics(m, full);
    cell->RobotKinematics(robot);
    for (int g : cell->robot_body_geoms) {
      for (int k = 0; k < 3; ++k)
        ASSERT_EQ(robot->geom_xpos[3 * g + k], full->geom_xpos[3 * g + k]);
      for (int k = 0; k < 9; ++k)
        ASSERT_EQ(robot->geom_xmat[9 * g + k], full->geom_xmat[9 * g + k]);
    }
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(robot->site_xpos[3 * cell->tcp_site + k], full->site_xpos[3 * cell->tcp_site + k]);
    }
  }
  EXPECT_EQ(cell->robot_body_geoms.size(), 13u);  // 8 links, 2 tools, 3 payloads
  mj_deleteData(full);
  mj_deleteData(robot);
}

TEST_F(CellModelTest, MujocoErrorsThrowInsteadOfEndingTheProcess) {
  hrc::InstallMujocoHandlers();
  EXPECT_THROW(mju_error("a fatal error"), MujocoError);
  // a model whose stack cannot hold one forward pass: MuJoCo raises an error inside mj_forward
  const std::string path =
      WriteTemp("tiny_stack.xml", EditedCell("<size nkey=\"1\"", "<size nkey=\"1\" nstack=\"16\""));
  std::string m = LoadError(path);
  EXPECT_NE(m.find(path + ": "), std::string::npos) << m;
  EXPECT_NE(m.find("Stack overflow"), std::string::npos) << m;
  // still here, and MuJoCo still works
  EXPECT_EQ(hrc_test::Cell()->model()->nv, kRobotDof);
}

}  // namespace
}  // namespace hrc
