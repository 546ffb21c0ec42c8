// hrc_render: renders an evaluation episode headless (OSMesa) into an H.264 MP4 with an
// overlay, and optionally draws its timeline plot.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app_common.h"
#include "hrc/render/episode_video.h"
#include "hrc/render/plot.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Render an evaluation episode of the HRC Twin cell headless into an H.264 MP4 with an "
      "overlay (time, action, speed override, halts, SSM zones around the human)."};
  hrc_app::CommonOptions common;
  std::string policy = "proactive-rule", out, timeline_png, timeline_csv, human_trace;
  std::string camera, width, height, fps, speed, max_seconds;
  uint64_t seed = 1000000;
  app.add_option("--policy", policy,
                 "baseline (" + hrc_app::PolicyNameList() + "), checkpoint file or run folder")
      ->capture_default_str();
  app.add_option("--seed", seed, "episode seed")
      ->check(hrc_app::SeedCheck())
      ->capture_default_str();
  app.add_option("--out", out, "the MP4 to write (H.264, yuv420p)");
  app.add_option("--camera", camera,
                 "camera of the cell model (render.camera: overview, top, side)");
  app.add_option("--width", width, "frame width in pixels, even (render.width)");
  app.add_option("--height", height, "frame height in pixels, even (render.height)");
  app.add_option("--fps", fps, "video frames per second (render.fps)");
  app.add_option("--speed", speed, "simulated seconds per video second (render.speed)");
  app.add_option("--max-seconds", max_seconds,
                 "simulated seconds to render, 0: whole episode (render.max_seconds)");
  app.add_option("--timeline", timeline_png, "also draw the episode timeline into this PNG");
  app.add_option("--timeline-csv", timeline_csv, "also write the episode timeline as CSV");
  app.add_option("--human-trace", human_trace,
                 "also write the human's trajectory as a trace for human.source=trace (t, x, y, "
                 "task at render.timeline_dt)");
  std::vector<std::string> curve_runs;
  std::string curves_png;
  app.add_option("--curves", curve_runs,
                 "training run folder(s) whose metrics.csv to draw as learning curves")
      ->take_all();
  app.add_option("--curves-out", curves_png, "the learning-curve PNG for --curves");
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    hrc::Config config = hrc_app::LoadConfig(common);
    // the app's own options are config keys too, validated the same way
    struct Option {
      const char* option;
      const char* key;
      const std::string* value;
    };
    const Option render_options[] = {{"--camera", "render.camera", &camera},
                                     {"--width", "render.width", &width},
                                     {"--height", "render.height", &height},
                                     {"--fps", "render.fps", &fps},
                                     {"--speed", "render.speed", &speed},
                                     {"--max-seconds", "render.max_seconds", &max_seconds}};
    for (const Option& o : render_options) {
      if (!o.value->empty()) hrc::SetConfigKey(o.option, o.key, *o.value, &config);
    }
    if (hrc_app::PrintRequested(common, config)) return 0;
    if (curve_runs.empty() != curves_png.empty()) {
      throw hrc_app::UsageError("--curves RUN_DIR... and --curves-out FILE.png go together");
    }
    if ((!timeline_png.empty() || !curves_png.empty()) && !hrc::GnuplotAvailable()) {
      throw std::runtime_error("plots need gnuplot (apt-get install -y gnuplot-nox)");
    }
    const bool episode =
        !out.empty() || !timeline_png.empty() || !timeline_csv.empty() || !human_trace.empty();
    if (!episode && curve_runs.empty()) {
      throw hrc_app::UsageError(
          "nothing to write: give --out FILE.mp4, --timeline FILE.png or --curves-out FILE.png");
    }
    // the input is refused before any output folder is made or any work is done
    hrc::PolicyFactory factory;
    if (episode) {
      factory = hrc_app::ResolvePolicy(policy, config);
      hrc::CheckEnvironment(config);  // the cell, its stopping table and trace fit the config
    }
    if (!out.empty()) {
      // frame size and camera are input too
      auto cell = hrc::CellModel::ForConfig(config.env);
      try {
        hrc::ValidateRenderOptions(
            cell->model(), {config.render.width, config.render.height, config.render.camera});
      } catch (const hrc::RenderError& e) {
        throw hrc::ConfigError(std::string("render: ") + e.what());
      }
    }
    // every output is checked before the work starts
    const std::pair<const char*, const std::string*> files[] = {{"--out", &out},
                                                                {"--timeline", &timeline_png},
                                                                {"--timeline-csv", &timeline_csv},
                                                                {"--human-trace", &human_trace},
                                                                {"--curves-out", &curves_png}};
    for (const auto& [option, path] : files) {
      if (!path->empty()) hrc::PrepareOutputFile(option, *path);
    }
    // every output is staged and committed together at the end: all replaced, or none
    hrc::OutputSet outputs;
    if (!curve_runs.empty()) {
      std::vector<hrc::LearningRun> runs;
      for (const std::string& dir : curve_runs) {
        runs.push_back({hrc_app::PolicyLabel(dir), dir + "/metrics.csv"});
      }
      hrc_app::WriteStaged(&outputs, curves_png, [&](const std::string& png) {
        hrc::PlotLearningCurves(runs, png, "Masked PPO learning curves");
      });
    }
    if (!episode) {
      outputs.Commit();
      std::printf("wrote %s\n", curves_png.c_str());
      return 0;
    }
    std::unique_ptr<hrc::Policy> p = factory();

    hrc::EpisodeVideoOptions options;
    options.render = config.render;
    options.render_frames = !out.empty();
    hrc::EpisodeVideoResult r;
    auto render = [&](const std::string& video) {
      options.video_path = video;
      r = hrc::RenderEpisode(config, hrc_app::PolicyLabel(policy), p.get(), seed, options);
    };
    if (out.empty()) {
      render("");
    } else {
      hrc_app::WriteStaged(&outputs, out, render);
    }
    if (!timeline_csv.empty()) outputs.Write(timeline_csv, hrc::TimelineCsv(r.timeline));
    if (!human_trace.empty()) outputs.Write(human_trace, hrc::HumanTraceCsv(r.timeline));
    const hrc::EpisodeStats& s = r.stats;
    if (!timeline_png.empty()) {
      char title[256];
      std::snprintf(title, sizeof title, "Episode timeline: %s, seed %llu (%.1f min, %d halt%s)",
                    hrc_app::PolicyLabel(policy).c_str(), static_cast<unsigned long long>(seed),
                    s.sim_s / 60, s.halts, s.halts == 1 ? "" : "s");
      hrc_app::WriteStaged(&outputs, timeline_png, [&](const std::string& png) {
        hrc::PlotTimeline(r.timeline, png, title);
      });
    }
    outputs.Commit();

    std::printf(
        "episode seed %llu, policy %s, %s physics: cycle time %.2f min, %d halts, "
        "min separation %.2f m, %s\n",
        static_cast<unsigned long long>(seed), policy.c_str(), hrc::PhysicsName(config.env.physics),
        s.sim_s / 60, s.halts, s.min_separation_m,
        s.success ? "order complete" : "order not complete");
    if (!out.empty()) {
      std::printf(
          "wrote %s: %d frames %dx%d at %g fps (%.1f s of video, %gx speed); "
          "rendering %.1f frames/s, overall %.1f frames/s\n",
          out.c_str(), r.frames, config.render.width, config.render.height, config.render.fps,
          r.frames / config.render.fps, config.render.speed,
          r.render_s > 0 ? r.frames / r.render_s : 0,
          r.frames_wall_s > 0 ? r.frames / r.frames_wall_s : 0);
    }
    for (const std::string* path : {&curves_png, &timeline_csv, &human_trace, &timeline_png}) {
      if (!path->empty()) std::printf("wrote %s\n", path->c_str());
    }
    return 0;
  });
}
