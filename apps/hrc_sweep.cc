// hrc_sweep: evaluates policies over a grid of one or two config keys (SSM parameters) and
// reports the trade-off between cycle time and halts.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "app_common.h"
#include "hrc/eval/sweep.h"
#include "hrc/render/plot.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Sweep SSM (or other numeric) config keys and evaluate policies at every grid point: "
      "CSV, Pareto front of cycle time vs halts, trade-off plot."};
  hrc_app::CommonOptions common;
  std::vector<std::string> policies, sweeps;
  int episodes = 20, threads = 0;
  uint64_t seed = 1000;
  std::string csv_path, png_path;
  app.add_option("--policy", policies,
                 "baseline (" + hrc_app::PolicyNameList() +
                     "), checkpoint file or run folder; repeat to compare")
      ->take_all()
      ->required();
  app.add_option("--sweep", sweeps,
                 "key=start:stop:step, e.g. ssm.v_human=1.0:2.0:0.25 (one or two)")
      ->required();
  app.add_option("--episodes", episodes, "episodes per policy and grid point")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the first episode (the same seeds at every point)")
      ->check(hrc_app::SeedCheck())
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--csv", csv_path, "write one CSV row per (policy, grid point)");
  app.add_option("--png", png_path, "draw the trade-off plot (cycle time vs halts) into this PNG");
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    hrc::Config config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, config)) return 0;
    if (sweeps.size() > 2)
      throw hrc::ConfigError("--sweep: at most two keys, got " + std::to_string(sweeps.size()));
    std::vector<hrc::SweepAxis> axes;
    for (const std::string& s : sweeps) axes.push_back(hrc::ParseSweepAxis(s, config));
    if (axes.size() == 2 && axes[0].key == axes[1].key) {
      throw hrc::ConfigError("--sweep: the two keys must differ, got '" + axes[0].key + "' twice");
    }
    hrc_app::RequireGnuplot(png_path);
    std::vector<hrc::SweepPolicy> swept;
    for (const std::string& p : policies)
      swept.push_back({hrc_app::PolicyLabel(p), hrc_app::ResolvePolicy(p, config)});
    std::vector<hrc::SweepPoint> grid = hrc::SweepGrid(axes);
    // every grid point's cell, stopping table and trace fit its config, before any work
    hrc::CheckSweep(config, grid);
    // every output is checked before the work starts
    if (!csv_path.empty()) hrc::PrepareOutputFile("--csv", csv_path);
    if (!png_path.empty()) hrc::PrepareOutputFile("--png", png_path);

    auto start = std::chrono::steady_clock::now();
    std::vector<hrc::SweepRow> rows =
        hrc::RunSweep(config, swept, grid, episodes, seed, threads, [](int done, int total) {
          if (done % 20 == 0 || done == total) {
            std::fprintf(stderr, "\r%d / %d episodes", done, total);
            if (done == total) std::fprintf(stderr, "\n");
          }
        });
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "%zu policies x %zu points x %d episodes (%s) in %.1f s wall\n",
                 swept.size(), grid.size(), episodes, hrc::PhysicsName(config.env.physics), wall);

    // the outputs are committed together at the end: all replaced, or none
    hrc::OutputSet outputs;
    if (!csv_path.empty()) outputs.Write(csv_path, hrc::SweepCsv(rows, axes));
    std::cout << hrc::SweepMarkdown(rows);
    // each policy's Pareto front, by cycle time
    for (const hrc::SweepPolicy& p : swept) {
      std::cout << "\nPareto front of " << p.name << ":";
      for (const hrc::SweepRow& r : rows) {
        if (r.policy == p.name && r.pareto) {
          char item[160];
          std::snprintf(item, sizeof item, " [%s: %.2f min, %.2f halts]", r.point.Label().c_str(),
                        r.result.Value(hrc::kCycleTimeMetric), r.result.Value(hrc::kHaltsMetric));
          std::cout << item;
        }
      }
      std::cout << "\n";
    }
    if (!png_path.empty()) {
      // points are labelled with their values only; the keys go in the title
      std::vector<hrc::TradeoffPoint> points;
      for (const hrc::SweepRow& r : rows) {
        std::string label;
        for (const auto& setting : r.point.settings) {
          char v[32];
          std::snprintf(v, sizeof v, "%s%g", label.empty() ? "" : ", ", setting.second);
          label += v;
        }
        const hrc::Summary& cycle = r.result.Metric(hrc::kCycleTimeMetric);
        const hrc::Summary& halts = r.result.Metric(hrc::kHaltsMetric);
        points.push_back(
            {r.policy, label, cycle.mean, cycle.ci95, halts.mean, halts.ci95, r.pareto});
      }
      std::string keys;
      for (const hrc::SweepAxis& a : axes) keys += (keys.empty() ? "" : ", ") + a.key;
      hrc_app::WriteStaged(&outputs, png_path, [&](const std::string& png) {
        hrc::PlotTradeoff(points, png,
                          "SSM trade-off, points labelled " + keys + " (" +
                              std::to_string(episodes) + " episodes per point, " +
                              hrc::PhysicsName(config.env.physics) + ")");
      });
    }
    outputs.Commit();
    if (!png_path.empty()) std::fprintf(stderr, "wrote %s\n", png_path.c_str());
    return 0;
  });
}
