// Offscreen rendering through OSMesa: frame size, content, orientation and bad options.
#include "hrc/render/renderer.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <memory>
#include <set>

#include "test_util.h"

namespace hrc {
namespace {

// a grey floor seen from above, a red box towards +y (the top of the image) and a blue box
// towards -y (the bottom)
constexpr char kScene[] = R"(
<mujoco>
  <compiler autolimits="true"/>
  <visual><global offwidth="64" offheight="64"/><quality shadowsize="0" offsamples="0"/></visual>
  <worldbody>
    <light pos="0 0 5" dir="0 0 -1" directional="true"/>
    <camera name="down" pos="0 0 4" xyaxes="1 0 0 0 1 0"/>
    <camera name="aside" pos="4 0 0.5" xyaxes="0 1 0 0 0 1"/>
    <geom type="plane" size="5 5 0.1" rgba="0.5 0.5 0.5 1"/>
    <geom type="box" pos="0 1 0.1" size="0.6 0.4 0.1" rgba="1 0 0 1"/>
    <geom type="box" pos="0 -1 0.1" size="0.6 0.4 0.1" rgba="0 0 1 1"/>
  </worldbody>
</mujoco>)";

class RendererTest : public hrc_test::MujocoTest {
 protected:
  void SetUp() override {
    MujocoTest::SetUp();
    char error[512] = "";
    auto vfs = std::make_unique<mjVFS>();  // ~2 MB: not on the stack
    mj_defaultVFS(vfs.get());
    mj_makeEmptyFileVFS(vfs.get(), "scene.xml", sizeof(kScene) - 1);
    int f = mj_findFileVFS(vfs.get(), "scene.xml");
    std::memcpy(vfs->filedata[f], kScene, sizeof(kScene) - 1);
    m_ = mj_loadXML("scene.xml", vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
    ASSERT_NE(m_, nullptr) << error;
    d_ = mj_makeData(m_);
    mj_forward(m_, d_);
  }
  void TearDown() override {
    mj_deleteData(d_);
    mj_deleteModel(m_);
    MujocoTest::TearDown();
  }
  // returns the mean (r, g, b) of rows [y0, y1) of `rgb`
  static std::array<double, 3> MeanRgb(const std::vector<unsigned char>& rgb, int w, int y0,
                                       int y1) {
    std::array<double, 3> mean{};
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < w; ++x) {
        for (int c = 0; c < 3; ++c) mean[c] += rgb[3 * (y * w + x) + c];
      }
    }
    for (double& v : mean) v /= double(w) * (y1 - y0);
    return mean;
  }
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
};

TEST_F(RendererTest, RendersRequestedSizeTopDown) {
  Renderer renderer(m_, {96, 64, "down"});
  const auto& rgb = renderer.Render(m_, d_, {});
  ASSERT_EQ(rgb.size(), 96u * 64 * 3);
  // the red box is in the top half, the blue one in the bottom half
  auto top = MeanRgb(rgb, 96, 0, 32), bottom = MeanRgb(rgb, 96, 32, 64);
  EXPECT_GT(top[0], top[2] + 20);
  EXPECT_GT(bottom[2], bottom[0] + 20);
}

TEST_F(RendererTest, FramesAreNotBlankAndFollowTheCamera) {
  Renderer down(m_, {64, 48, "down"});
  std::vector<unsigned char> a = down.Render(m_, d_, {});
  int distinct = 0;
  for (size_t i = 3; i < a.size(); i += 3) distinct += a[i] != a[0] || a[i + 2] != a[2];
  EXPECT_GT(distinct, 100) << "a blank frame";
}

TEST_F(RendererTest, OtherCameraGivesOtherImage) {
  std::vector<unsigned char> a, b;
  {
    Renderer r(m_, {64, 48, "down"});
    a = r.Render(m_, d_, {});
  }
  {
    Renderer r(m_, {64, 48, "aside"});
    b = r.Render(m_, d_, {});
  }
  EXPECT_NE(a, b);
}

TEST_F(RendererTest, DecorGeomsAndOverlayAreDrawn) {
  Renderer renderer(m_, {64, 48, "down"});
  std::vector<unsigned char> plain = renderer.Render(m_, d_, {});
  FrameDecor decor;
  mjvGeom g;
  const float green[4] = {0, 1, 0, 1};
  const mjtNum size[3] = {0.5, 0.5, 0.5}, pos[3] = {0, 0, 1};
  mjv_initGeom(&g, mjGEOM_SPHERE, size, pos, nullptr, green);
  decor.geoms.push_back(g);
  std::vector<unsigned char> with_geom = renderer.Render(m_, d_, decor);
  // the frame centre turns green
  size_t c = 3 * (24 * 64 + 32);
  EXPECT_GT(with_geom[c + 1], with_geom[c] + 50);
  EXPECT_NE(plain, with_geom);
  FrameDecor text;
  text.overlay.push_back({"time", "00:01.0"});
  EXPECT_NE(renderer.Render(m_, d_, text), plain);
}

TEST_F(RendererTest, RejectsOddOrOutOfRangeSizes) {
  for (auto [w, h] : {std::pair{63, 48}, {64, 47}, {8, 8}, {8192, 64}}) {
    try {
      Renderer r(m_, {w, h, "down"});
      ADD_FAILURE() << w << "x" << h << " accepted";
    } catch (const RenderError& e) {
      EXPECT_NE(std::string(e.what()).find("even number of pixels in [16, 4096]"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST_F(RendererTest, RejectsUnknownCameraListingKnownOnes) {
  try {
    Renderer r(m_, {64, 48, "nope"});
    ADD_FAILURE() << "unknown camera accepted";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'nope': not in the model (cameras: down, aside)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(CameraNames(m_), (std::vector<std::string>{"down", "aside"}));
}

TEST_F(RendererTest, RendersTheCellModel) {
  auto cell = hrc_test::Cell();
  mjData* d = mj_makeData(cell->model());
  mj_forward(cell->model(), d);
  for (const char* camera : {"overview", "top", "side"}) {
    Renderer r(cell->model(), {160, 120, camera});
    const auto& rgb = r.Render(cell->model(), d, {});
    std::set<int> colours;
    for (size_t i = 0; i < rgb.size(); i += 3) {
      colours.insert(rgb[i] << 16 | rgb[i + 1] << 8 | rgb[i + 2]);
    }
    EXPECT_GT(colours.size(), 50u) << camera;
  }
  mj_deleteData(d);
}

}  // namespace
}  // namespace hrc
