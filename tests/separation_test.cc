#include "hrc/twin/separation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "hrc/base/rng.h"
#include "hrc/twin/twin.h"
#include "test_util.h"

namespace hrc {
namespace {

class SeparationTest : public hrc_test::MujocoTest {};

// the distance from `x` to the segment p0-p1
double SegmentDistance(const double x[3], const double p0[3], const double p1[3]) {
  double d[3], v[3];
  mju_sub3(d, p1, p0);
  mju_sub3(v, x, p0);
  const double len2 = mju_dot3(d, d);
  const double t = len2 > 0 ? std::clamp(mju_dot3(v, d) / len2, 0.0, 1.0) : 0.0;
  double closest[3];
  mju_addScl3(closest, p0, d, t);
  return mju_dist3(x, closest);
}

TEST_F(SeparationTest, GeomCapsuleBoundsEveryGeomTheSsmMeasures) {
  // the links, tools and payloads at random poses: every extreme point of a geom lies in its
  // capsule, and a box's corners touch it (the capsule is no larger than the box needs)
  const auto cell = hrc_test::Cell();
  const mjModel* m = cell->model();
  mjData* d = mj_makeData(m);
  std::vector<int> geoms = cell->robot_geoms;
  for (int g : cell->geom_tool) geoms.push_back(g);
  for (int g : cell->geom_payload) geoms.push_back(g);
  Rng rng(3);
  int boxes = 0;
  for (int pose = 0; pose < 20; ++pose) {
    for (int i = 0; i < kRobotDof; ++i) {
      d->qpos[cell->qpos_adr[i]] = (rng.Next() % 2001 / 1000.0 - 1) * (i == 0 ? 1.7 : 3.0);
    }
    mj_forward(m, d);
    for (int g : geoms) {
      const Capsule c = GeomCapsule(m, d, g);
      const mjtNum* size = m->geom_size + 3 * g;
      // extreme points in the geom's frame
      std::vector<std::array<double, 3>> local;
      switch (m->geom_type[g]) {
        case mjGEOM_SPHERE:
          for (int a = 0; a < 3; ++a) {
            for (double s : {-1.0, 1.0}) {
              std::array<double, 3> x{};
              x[a] = s * size[0];
              local.push_back(x);
            }
          }
          break;
        case mjGEOM_CAPSULE:
        case mjGEOM_CYLINDER:
          for (double z : {-1.0, 1.0}) {
            for (double s : {-1.0, 1.0}) {
              local.push_back({s * size[0], 0, z * size[1]});
              local.push_back({0, s * size[0], z * size[1]});
            }
          }
          break;
        default:
          for (int k = 0; k < 8; ++k) {
            local.push_back({(k & 1 ? 1 : -1) * size[0], (k & 2 ? 1 : -1) * size[1],
                             (k & 4 ? 1 : -1) * size[2]});
          }
      }
      double farthest = 0;
      for (const auto& x : local) {
        double world[3];
        mju_mulMatVec(world, d->geom_xmat + 9 * g, x.data(), 3, 3);
        mju_addTo3(world, d->geom_xpos + 3 * g);
        const double dist = SegmentDistance(world, c.p0, c.p1);
        EXPECT_LE(dist, c.radius + 1e-9) << "geom " << g << " pose " << pose;
        farthest = std::max(farthest, dist);
      }
      if (m->geom_type[g] == mjGEOM_BOX) {
        EXPECT_NEAR(farthest, c.radius, 1e-9) << "geom " << g;
        ++boxes;
      }
    }
  }
  EXPECT_GT(boxes, 0);
  mj_deleteData(d);
}

TEST_F(SeparationTest, ApproachSpeedIsTheRateTheSeparationShrinks) {
  // with the human standing still, the separation shrinks at the approach speed the SSM read
  Config c = hrc_test::MakeConfig({"ssm.model=iso15066_speed", "env.skip_free_ticks=false"});
  Twin twin(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  twin.Reset(1);
  twin.HoldHuman(kZoneFeederA, 600);
  const double dt = c.env.control_dt;
  int compared = 0;
  double worst = 0, sum = 0;
  for (int action : {kPieceAToBoxL, kPieceAToBoxL, kPieceBToBoxR, kPieceAToBoxL}) {
    twin.StartAction(action);
    double last_d = twin.separation(), last_v = 0;
    for (int i = 0; i < 100000 && twin.busy(); ++i) {
      twin.Tick();
      const double d = twin.separation(), v = twin.approach_speed();
      // over one tick at a steady speed: the separation fell by the speed times the tick
      if (last_v > 0.2 && v > 0.2 && std::abs(v - last_v) < 0.02 * last_v) {
        const double error = std::abs((last_d - d) / dt - last_v) / last_v;
        worst = std::max(worst, error);
        sum += error;
        ++compared;
      }
      last_d = d;
      last_v = v;
    }
  }
  // to first order: the closest points slide along the geometry as the robot moves
  EXPECT_GT(compared, 20);
  EXPECT_LT(sum / compared, 0.02);
  EXPECT_LT(worst, 0.1);
}

}  // namespace
}  // namespace hrc
