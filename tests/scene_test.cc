#include "hrc/render/scene.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "test_util.h"

namespace hrc {
namespace {

class SceneTest : public hrc_test::MujocoTest {
 protected:
  static Config FarHuman() {
    return hrc_test::MakeConfig({"human.desk_s.min=3600", "human.desk_s.max=3600"});
  }
  static void RunAction(Twin* twin, int action) {
    twin->StartAction(action);
    for (int i = 0; i < 100000 && twin->busy(); ++i) twin->Tick();
  }
};

TEST_F(SceneTest, ShowsTheLogicalStateWithoutTouchingTheTwin) {
  const CellModel& cell = *hrc_test::Cell();
  const mjModel* shared = cell.model();
  std::vector<float> rgba_before(shared->geom_rgba, shared->geom_rgba + 4 * shared->ngeom);
  Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), FarHuman());
  twin.Reset(2);
  RunAction(&twin, kPieceBToBoxR);
  SceneView view(cell);
  view.Update(twin);
  const mjModel* m = view.model();
  // the scene's geoms by their MJCF names (the description's display rows name them)
  auto geom = [&](const char* name) {
    const int id = mj_name2id(shared, mjOBJ_GEOM, name);
    EXPECT_GE(id, 0) << name;
    return id;
  };
  EXPECT_EQ(m->geom_rgba[4 * geom("box_r_p0") + 3], 1);
  EXPECT_EQ(m->geom_rgba[4 * geom("box_r_p1") + 3], 0);
  EXPECT_EQ(m->geom_rgba[4 * geom("feeder_b_p11") + 3], 0);  // 11 left
  EXPECT_EQ(m->geom_rgba[4 * geom("feeder_b_p10") + 3], 1);
  const double* human = view.data()->mocap_pos + 3 * cell.mocap_human;
  EXPECT_DOUBLE_EQ(human[0], twin.human().position[0]);
  EXPECT_DOUBLE_EQ(human[2], cell.layout().human_half[2]);
  EXPECT_EQ(m->geom_rgba[4 * cell.geom_tool[kComponentGripper] + 3], 1);
  RunAction(&twin, kToolChange);
  view.Update(twin);
  EXPECT_EQ(twin.mounted_tool(), kCrateGripper);
  EXPECT_EQ(m->geom_rgba[4 * cell.geom_tool[kCrateGripper] + 3], 1);
  EXPECT_EQ(m->geom_rgba[4 * cell.geom_tool[kComponentGripper] + 3], 0);
  // the crate tool left the rack (parked below the floor); the component tool is back on it
  EXPECT_LT(view.data()->mocap_pos[3 * cell.mocap_rack_tool[kCrateGripper] + 2], 0);
  EXPECT_GT(view.data()->mocap_pos[3 * cell.mocap_rack_tool[kComponentGripper] + 2], 1);
  // the view's robot pose is the twin's
  for (int g : cell.robot_geoms) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(view.data()->geom_xpos[3 * g + i], twin.data()->geom_xpos[3 * g + i]);
    }
  }
  // the shared model was never written
  EXPECT_EQ(0, std::memcmp(rgba_before.data(), shared->geom_rgba, rgba_before.size() * 4));
}

}  // namespace
}  // namespace hrc
