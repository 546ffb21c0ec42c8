// hrc_frontier: evaluates scheduling policies (each with its own settings, e.g. the planner's
// trade-off knob) on the same seeds and reports the Pareto front of cycle time against halts
// and each policy's gap to a bound policy (the clairvoyant tree search) at equal or fewer halts.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "app_common.h"
#include "hrc/eval/frontier.h"
#include "hrc/render/plot.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Evaluate policies on the same seeds: Pareto front of cycle time vs halts and every "
      "policy's gap to the bound (the clairvoyant tree search) at equal or fewer halts."};
  hrc_app::CommonOptions common;
  std::vector<std::string> points;
  std::string bound = "tree-clairvoyant", csv_path, png_path;
  int episodes = 50, threads = 0;
  uint64_t seed = 1000000;
  app.add_option("--point", points,
                 "[NAME|]POLICY[@key=value...]: a baseline (" + hrc_app::PolicyNameList() +
                     "), checkpoint or run folder, with settings, e.g. "
                     "rollout@reward.lambda=0.01; repeat")
      ->take_all();
  CLI::Option* bound_option =
      app.add_option("--bound", bound,
                     "the policy (or point name) whose points bound the others; with --replot, "
                     "given: re-marks the bound rows, absent: keeps the CSV's")
          ->capture_default_str();
  app.add_option("--episodes", episodes, "episodes per point")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the first episode (the same seeds at every point)")
      ->check(hrc_app::SeedCheck())
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--csv", csv_path, "write one CSV row per point");
  app.add_option("--png", png_path, "draw cycle time vs halts with 95% CIs and the front");
  std::string replot;
  app.add_option(
      "--replot", replot,
      "redraw --png and print the table from a CSV this app wrote, or rows of several (no "
      "evaluation)");
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    hrc::Config config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, config)) return 0;
    hrc_app::RequireGnuplot(png_path);
    if (replot.empty() && points.empty()) throw hrc_app::UsageError("--point is required");
    if (!replot.empty() && (!points.empty() || !csv_path.empty())) {
      throw hrc_app::UsageError("--replot redraws a CSV; drop --point and --csv");
    }
    // every point and output is checked before the work starts
    std::vector<hrc::FrontierRow> rows;
    if (!replot.empty()) {
      std::string text;
      try {
        text = hrc::ReadFile(replot, "frontier CSV");
      } catch (const hrc::IoError& e) {
        throw hrc_app::UsageError(std::string("--replot ") + e.what());
      }
      rows = hrc::ReadFrontierCsv(text, replot);
      episodes = static_cast<int>(rows[0].result.episodes.size());
      config.env.physics =
          rows[0].result.physics == "dynamic" ? hrc::Physics::kDynamic : hrc::Physics::kKinematic;
    }
    std::vector<hrc::PolicyFactory> factories;
    for (const std::string& text : points) {
      hrc::FrontierRow row;
      row.spec = hrc::ParseFrontierSpec(text, config);
      const std::string& p = row.spec.policy;
      if (!row.spec.name.empty()) {
        row.label = row.spec.name;
      } else if (hrc::FindRegisteredPolicy(p)) {
        row.label = p;
      } else {
        row.label = "PPO " + hrc_app::PolicyLabel(p);  // a checkpoint or run folder
      }
      factories.push_back(
          hrc_app::ResolvePolicy(row.spec.policy, hrc::ApplySpec(config, row.spec)));
      rows.push_back(std::move(row));
    }
    if (bound_option->count() > 0 &&
        std::none_of(rows.begin(), rows.end(), [&](const hrc::FrontierRow& r) {
          return r.spec.policy == bound || r.label == bound;
        })) {
      throw hrc_app::UsageError("--bound '" + bound +
                                "': no point has that policy or name; give one of the points' "
                                "policies or names");
    }
    // every point's cell, stopping table and trace fit its config, before any work
    for (const hrc::FrontierRow& row : rows) {
      if (replot.empty()) hrc::CheckEnvironment(hrc::ApplySpec(config, row.spec));
    }
    if (!csv_path.empty()) hrc::PrepareOutputFile("--csv", csv_path);
    if (!png_path.empty()) hrc::PrepareOutputFile("--png", png_path);

    for (size_t i = 0; i < rows.size() && replot.empty(); ++i) {
      hrc::FrontierRow& row = rows[i];
      row.result = hrc::Evaluate(hrc::ApplySpec(config, row.spec), row.label, factories[i],
                                 episodes, seed, threads);
      std::fprintf(stderr, "%s %s: %d episodes in %.1f s wall\n", row.label.c_str(),
                   row.spec.SettingLabel().c_str(), episodes, row.result.wall_s);
    }
    if (replot.empty() || bound_option->count() > 0) {
      hrc::MarkFrontier(bound, &rows);
    } else {
      hrc::MarkFront(&rows);  // rows may have been gathered from several runs
    }
    std::cout << hrc::FrontierMarkdown(rows);
    // the outputs are committed together at the end: all replaced, or none
    hrc::OutputSet outputs;
    if (!csv_path.empty()) outputs.Write(csv_path, hrc::FrontierCsv(rows));
    if (!png_path.empty()) {
      // points are labelled with the settings that vary along their line; a point that finishes
      // less than half of its orders is no operating point and stays in the table only
      std::vector<hrc::TradeoffPoint> plotted;
      for (const hrc::FrontierRow& r : rows) {
        const hrc::EvalResult& e = r.result;
        if (e.Value(hrc::kSuccessMetric) < 0.5) continue;
        hrc::FrontierSpec varying = r.spec;
        varying.settings.clear();
        for (const auto& setting : r.spec.settings) {
          for (const hrc::FrontierRow& other : rows) {
            if (other.label != r.label) continue;
            bool same = false;
            for (const auto& o : other.spec.settings) same = same || o == setting;
            if (!same) {
              varying.settings.push_back(setting);
              break;
            }
          }
        }
        const hrc::Summary& cycle = e.Metric(hrc::kCycleTimeMetric);
        const hrc::Summary& halts = e.Metric(hrc::kHaltsMetric);
        plotted.push_back({r.label, varying.SettingLabel(), cycle.mean, cycle.ci95, halts.mean,
                           halts.ci95, r.front});
      }
      hrc_app::WriteStaged(&outputs, png_path, [&](const std::string& png) {
        hrc::PlotTradeoff(plotted, png,
                          "Scheduling frontier: " + std::to_string(episodes) +
                              " episodes from seed " + std::to_string(seed) + " (" +
                              hrc::PhysicsName(config.env.physics) +
                              "); circled: Pareto front; success >= 50% only");
      });
    }
    outputs.Commit();
    if (!png_path.empty()) std::fprintf(stderr, "wrote %s\n", png_path.c_str());
    return 0;
  });
}
