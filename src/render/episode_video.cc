#include "hrc/render/episode_video.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include "hrc/env/episode.h"
#include "hrc/render/scene.h"
#include "hrc/render/video.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/human.h"

namespace hrc {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// appends the outline of the human box grown by `r` (a rounded rectangle) as thin capsules
void AddOutline(const Point2& center, const Point3& half, double r, double width,
                const float rgba[4], std::vector<mjvGeom>* geoms) {
  const double hx = half[0], hy = half[1], z = 0.015;
  const int arc = 6;  // segments per quarter circle
  const double corner[4][2] = {{hx, hy}, {-hx, hy}, {-hx, -hy}, {hx, -hy}};
  std::vector<std::array<double, 2>> points;
  for (int c = 0; c < 4; ++c) {
    for (int k = 0; k <= arc; ++k) {
      double a = (c + double(k) / arc) * M_PI / 2;
      points.push_back(
          {center[0] + corner[c][0] + r * std::cos(a), center[1] + corner[c][1] + r * std::sin(a)});
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& a = points[i];
    const auto& b = points[(i + 1) % points.size()];
    mjvGeom g;
    mjv_initGeom(&g, mjGEOM_CAPSULE, nullptr, nullptr, nullptr, rgba);
    mjv_makeConnector(&g, mjGEOM_CAPSULE, width, a[0], a[1], z, b[0], b[1], z);
    g.category = mjCAT_DECOR;
    g.emission = 0.6f;
    geoms->push_back(g);
  }
}

const char* ZoneName(SsmZone zone) {
  return zone == SsmZone::kStop ? "stop" : zone == SsmZone::kSlow ? "slow" : "free";
}

// the goal filter's belief next to the truth: the two most likely zones and the true target
// as text, and a bar in front of every zone as tall as its posterior (the true target's on a
// white disc)
void AddBelief(const Twin& twin, const IntentEstimate& belief, FrameDecor* decor) {
  const auto& zones = twin.process().cell().zones();
  const int n = static_cast<int>(zones.size());
  std::vector<int> order(n);
  for (int z = 0; z < n; ++z) order[z] = z;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return belief.belief[a] > belief.belief[b]; });
  char text[128];
  std::snprintf(text, sizeof text, "%s %.2f, %s %.2f", zones[order[0]].label.c_str(),
                belief.belief[order[0]], zones[order[n > 1 ? 1 : 0]].label.c_str(),
                belief.belief[order[n > 1 ? 1 : 0]]);
  decor->overlay.push_back({"belief (filter)", text});
  const int target = twin.human().target_zone();
  decor->overlay.push_back({"true target", zones[target].label});
  std::snprintf(text, sizeof text, "%.1f s", belief.leave_s);
  decor->overlay.push_back({"expected to leave in", text});
  const CellLayout& layout = twin.cell().layout();
  static const float kBar[4] = {0.15f, 0.35f, 0.95f, 0.85f};
  static const float kTarget[4] = {1.0f, 1.0f, 1.0f, 1.0f};
  for (int z = 0; z < n; ++z) {
    const Point2& p = layout.zone[z];
    const double height = 0.02 + 0.8 * belief.belief[z];
    mjvGeom g;
    const mjtNum size[3] = {0.07, height / 2, 0};  // a cylinder: radius, half-length
    // in front of the zone (towards the overview camera), where the human does not hide it
    const mjtNum pos[3] = {p[0], p[1] - 0.45, height / 2};
    mjv_initGeom(&g, mjGEOM_CYLINDER, size, pos, nullptr, kBar);
    g.category = mjCAT_DECOR;
    decor->geoms.push_back(g);
    if (z == target) {
      const mjtNum ring[3] = {0.12, 0.005, 0};
      const mjtNum at[3] = {p[0], p[1] - 0.45, 0.005};
      mjv_initGeom(&g, mjGEOM_CYLINDER, ring, at, nullptr, kTarget);
      g.category = mjCAT_DECOR;
      g.emission = 0.8f;
      decor->geoms.push_back(g);
    }
  }
}

}  // namespace

FrameDecor DecorateFrame(const Twin& twin, const std::string& policy_name,
                         const IntentEstimate* belief) {
  FrameDecor decor;
  const Ssm& ssm = twin.ssm();
  SsmZone zone = ssm.Zone(twin.separation());
  char text[128];
  double t = std::round(twin.time() * 10) / 10;  // 59.96 s shows as 01:00.0, not 00:60.0
  std::snprintf(text, sizeof text, "%02d:%04.1f", static_cast<int>(t / 60), std::fmod(t, 60.0));
  decor.overlay.push_back({"time", text});
  decor.overlay.push_back({"policy", policy_name});
  decor.overlay.push_back({"action", twin.process().cell().ActionName(twin.current_action())});
  std::snprintf(text, sizeof text, "%.2f", twin.speed_override());
  decor.overlay.push_back({"speed override", text});
  if (twin.separation() < 100) {
    std::snprintf(text, sizeof text, "%.2f m (%s)", twin.separation(), ZoneName(zone));
  } else {
    std::snprintf(text, sizeof text, "- (%s)", ZoneName(zone));
  }
  decor.overlay.push_back({"separation", text});
  decor.overlay.push_back({"halts", std::to_string(twin.counters().halts)});
  const HumanState& human = twin.human();
  decor.overlay.push_back({"human", std::string(twin.process().cell().TaskName(human.task)) +
                                        (human.walking ? " (walking)" : "")});

  // the zones around the human, coloured by the zone the robot is in
  static const float kColour[3][4] = {
      {0.15f, 0.75f, 0.3f, 1}, {1.0f, 0.65f, 0.0f, 1}, {0.9f, 0.1f, 0.1f, 1}};
  const float* colour = kColour[static_cast<int>(zone)];
  float faint[4] = {colour[0], colour[1], colour[2], 1};
  for (int i = 0; i < 3; ++i) faint[i] = 0.55f * colour[i] + 0.45f;
  const Point3& half = twin.cell().layout().human_half;
  AddOutline(human.position, half, ssm.ProtectiveDistance(), 0.022, colour, &decor.geoms);
  AddOutline(human.position, half, ssm.SlowDistance(), 0.014, faint, &decor.geoms);
  if (belief) AddBelief(twin, *belief, &decor);
  return decor;
}

EpisodeVideoResult RenderEpisode(const Config& config, const std::string& policy_name,
                                 Policy* policy, uint64_t seed, const EpisodeVideoOptions& o) {
  auto cell = CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const Planner>(cell, config.robot);
  Env env(cell, planner, config);
  const RenderConfig& rc = o.render;
  RenderOptions ro{rc.width, rc.height, rc.camera};
  std::optional<Renderer> renderer;
  std::optional<VideoWriter> video;
  if (o.render_frames) {
    renderer.emplace(env.twin().model(), ro);
    if (!o.video_path.empty()) video.emplace(o.video_path, rc.width, rc.height, rc.fps);
  }

  EpisodeVideoResult result;
  TimelineRecorder recorder(rc.timeline_dt);
  const double frame_dt = rc.speed / rc.fps;  // simulated seconds per frame
  const double until = rc.max_seconds > 0 ? rc.max_seconds : 1e300;
  double next_frame = 0;
  // frames are drawn from a scene view of their own: the twin is only read
  SceneView scene(env.twin().cell());
  auto start = Clock::now();
  env.on_tick = [&](const Twin& twin) {
    recorder.Record(twin);
    if (!renderer || twin.time() > until) return;
    if (twin.time() + 1e-9 < next_frame) return;
    auto t0 = Clock::now();
    scene.Update(twin);
    // tracked mode: the goal filter's belief next to the truth
    std::optional<IntentEstimate> belief;
    if (config.perception.mode == PerceptionMode::kTracked) belief = env.intent_estimate();
    const auto& rgb = renderer->Render(
        scene.model(), scene.data(), DecorateFrame(twin, policy_name, belief ? &*belief : nullptr));
    result.render_s += Seconds(t0);
    // a tick may cover several frames at slow speeds: repeat the frame
    while (next_frame <= twin.time() + 1e-9 && next_frame < until - 1e-9) {
      if (video) video->Write(rgb);
      ++result.frames;
      next_frame += frame_dt;
    }
    result.frames_wall_s = Seconds(start);
  };
  result.stats = RunEpisode(&env, policy, seed).stats;
  env.on_tick = nullptr;
  if (video) video->Close();
  result.wall_s = Seconds(start);
  result.timeline = recorder.timeline();
  return result;
}

}  // namespace hrc
