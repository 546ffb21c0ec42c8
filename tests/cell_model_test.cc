#include "hrc/cell_model.h"

#include <gtest/gtest.h>

#include <fstream>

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

}  // namespace
}  // namespace hrc
