// hrc_eval: evaluates policies over seeded episodes and prints the metrics table of
// docs/DESIGN.md#evaluation-metrics.
#include <cstdio>
#include <iostream>

#include "app_common.h"
#include "hrc/env/observation.h"
#include "hrc/eval/eval.h"
#include "hrc/eval/regression.h"
#include "hrc/render/plot.h"
#include "hrc/serve/remote_policy.h"

int main(int argc, char** argv) {
  CLI::App app{"Evaluate scheduling policies on the HRC Twin cell over seeded episodes."};
  hrc_app::CommonOptions common;
  std::vector<std::string> policies;
  std::string profiles_dir;
  int episodes = 20, threads = 0;
  uint64_t seed = 1000;
  std::string json_path, csv_path;
  bool obs_table = false;
  std::string intent_png, calibration_png, remote, token_file;
  const std::string names = hrc_app::PolicyNameList();
  app.add_option("--policy", policies,
                 "baseline (" + names + "), checkpoint file or run folder; repeat to compare")
      ->take_all();
  app.add_option("--episodes", episodes, "episodes per policy")->check(CLI::Range(1, 100000));
  app.add_option("--seed", seed, "seed of the first episode (episode i uses seed + i)")
      ->check(hrc_app::SeedCheck());
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--json", json_path,
                 "write the metrics as JSON (last policy if several: "
                 "one file per policy, NAME inserted before .json)");
  app.add_option("--csv", csv_path, "write one CSV row per episode");
  app.add_option("--profiles", profiles_dir,
                 "evaluate every policy under each *.yaml in this folder (operator profiles, "
                 "applied after --config, before --set): one row per profile and policy");
  app.add_option("--intent-png", intent_png,
                 "perception.mode=tracked: draw the goal-inference accuracy against seconds "
                 "before arrival (one curve per policy) into this PNG");
  app.add_option("--calibration-png", calibration_png,
                 "perception.mode=tracked: draw the goal filter's calibration (zone posterior "
                 "reliability, predicted against observed seconds to arrival and to leaving; one "
                 "curve per policy) into this PNG");
  app.add_option("--remote", remote,
                 "also evaluate the policy a running hrc_serve serves at this URL "
                 "(http://HOST:PORT), asked at every decision; reported as 'remote'");
  app.add_option("--token-file", token_file, "with --remote: the server's bearer token file");
  app.add_flag("--obs-table", obs_table,
               "print the observation layout of the perception mode in force as Markdown and exit");
  std::string baseline_path, physics_only;
  bool bless = false;
  app.add_option("--baseline", baseline_path,
                 "regression check: evaluate the baseline file's policies on its seeds, print "
                 "old vs new, exit 1 if a metric is outside tolerance");
  app.add_flag("--bless", bless, "with --baseline: write the measured values as the new baseline");
  app.add_option("--physics-only", physics_only, "with --baseline: check only this fidelity mode")
      ->check(CLI::IsMember({"kinematic", "dynamic"}));
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    hrc::Config config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, config)) return 0;
    if (obs_table) {
      const auto cell = hrc::Cell::Load(config.env.cell);
      std::cout << "Observation layout '" << hrc::ObservationLayoutName(config.perception.mode)
                << "' (perception.mode), " << hrc::ObsDim(*cell, config.perception.mode)
                << " floats (cell '" << cell->name() << "'):\n\n"
                << hrc::ObservationTableMarkdown(*cell, config.perception.mode);
      return 0;
    }
    if (!baseline_path.empty()) {
      if (!policies.empty() || !profiles_dir.empty()) {
        throw hrc_app::UsageError("--baseline evaluates the baseline file's own policies; drop " +
                                  std::string(policies.empty() ? "--profiles" : "--policy"));
      }
      hrc::Baseline baseline = hrc::LoadBaseline(baseline_path);
      hrc::CheckEnvironment(config);
      if (bless) hrc::PrepareOutputFile("--baseline", baseline_path);
      std::vector<hrc::EntryCheck> checks = hrc::CheckBaseline(
          baseline, config, [&](const std::string& p) { return hrc_app::ResolvePolicy(p, config); },
          threads, physics_only);
      std::cout << hrc::RegressionReport(checks);
      if (bless) {
        hrc::WriteFileAtomic(baseline_path, hrc::BaselineYaml(hrc::Bless(baseline, checks)));
        std::fprintf(stderr, "blessed %s with the values measured now\n", baseline_path.c_str());
        return 0;
      }
      int failed = 0, total = 0;
      for (const hrc::EntryCheck& c : checks) {
        for (const hrc::MetricCheck& m : c.metrics) failed += !m.ok, ++total;
      }
      if (failed > 0) {
        std::fprintf(stderr,
                     "regression: %d of %d metrics outside tolerance (table above); if the "
                     "change is intended, re-bless: hrc_eval --baseline %s --bless\n",
                     failed, total, baseline_path.c_str());
        return 1;
      }
      std::fprintf(stderr, "baseline %s: all %d metrics within tolerance\n", baseline_path.c_str(),
                   total);
      return 0;
    }
    if (bless || !physics_only.empty()) {
      throw hrc_app::UsageError("--bless and --physics-only need --baseline FILE");
    }
    if (policies.empty() && remote.empty()) policies = {"greedy"};
    if (!remote.empty() && !profiles_dir.empty()) {
      throw hrc_app::UsageError(
          "--remote and --profiles: evaluate the remote policy without "
          "--profiles");
    }
    if (!profiles_dir.empty()) {
      if (!json_path.empty() || !csv_path.empty()) {
        throw hrc_app::UsageError("--profiles prints one table; drop --json and --csv");
      }
      std::vector<std::string> files = hrc_app::ProfileFiles(profiles_dir);
      // every profile and policy is loaded before the work starts
      std::vector<hrc::Config> configs;
      std::vector<std::vector<hrc::PolicyFactory>> made;
      for (const std::string& f : files) {
        configs.push_back(hrc_app::LoadConfigWithProfile(common, f));
        hrc::CheckEnvironment(configs.back());
        made.emplace_back();
        for (const std::string& p : policies)
          made.back().push_back(hrc_app::ResolvePolicy(p, configs.back()));
      }
      std::vector<hrc::EvalResult> results;
      std::vector<std::string> labels;
      for (size_t i = 0; i < files.size(); ++i) {
        const std::string name = std::filesystem::path(files[i]).stem().string();
        for (size_t k = 0; k < policies.size(); ++k) {
          hrc::EvalResult r =
              hrc::Evaluate(configs[i], policies[k], made[i][k], episodes, seed, threads);
          std::fprintf(stderr, "%s / %s: %d episodes in %.1f s wall\n", name.c_str(),
                       policies[k].c_str(), episodes, r.wall_s);
          results.push_back(std::move(r));
          labels.push_back(name);
        }
      }
      std::cout << hrc::MarkdownTable(results, "profile", labels);
      return 0;
    }
    std::vector<hrc::PolicyFactory> factories;
    for (const std::string& p : policies) factories.push_back(hrc_app::ResolvePolicy(p, config));
    if (!remote.empty()) {
      // the twin runs here; the server decides
      const std::string token = token_file.empty() ? "" : hrc_app::ReadTokenFile(token_file);
      policies.push_back("remote");
      factories.push_back(hrc::RemotePolicyFactory(remote, token));
    }
    hrc::CheckEnvironment(config);  // the cell, its stopping table and trace fit the config
    const bool tracked = config.perception.mode == hrc::PerceptionMode::kTracked;
    const std::pair<const char*, std::string> plots[] = {{"--intent-png", intent_png},
                                                         {"--calibration-png", calibration_png}};
    for (const auto& [option, png] : plots) {
      if (png.empty()) continue;
      if (!tracked) {
        throw hrc_app::UsageError(std::string(option) +
                                  ": goal inference runs only with --set perception.mode=tracked");
      }
      if (!hrc::GnuplotAvailable()) {
        throw std::runtime_error(std::string(option) +
                                 " needs gnuplot (apt-get install -y gnuplot-nox)");
      }
    }
    // every output is checked before the work starts (and after the input is)
    std::vector<std::string> json_paths;
    for (size_t k = 0; k < policies.size() && !json_path.empty(); ++k) {
      std::string path = json_path;
      if (policies.size() > 1) {
        size_t dot = path.rfind(".json");
        path = (dot == std::string::npos ? path : path.substr(0, dot)) + "." + std::to_string(k) +
               ".json";
      }
      hrc::PrepareOutputFile("--json", path);
      json_paths.push_back(path);
    }
    if (!csv_path.empty()) hrc::PrepareOutputFile("--csv", csv_path);
    for (const auto& [option, png] : plots) {
      if (!png.empty()) hrc::PrepareOutputFile(option, png);
    }
    // every output is staged and committed together at the end: all replaced, or none
    hrc::OutputSet outputs;
    std::vector<hrc::EvalResult> results;
    std::string csv;
    for (size_t k = 0; k < policies.size(); ++k) {
      const std::string& p = policies[k];
      hrc::EvalResult r = hrc::Evaluate(config, p, factories[k], episodes, seed, threads);
      std::fprintf(stderr, "%s: %d episodes in %.1f s wall\n", p.c_str(), episodes, r.wall_s);
      if (const double faults = r.Value(hrc::kPhysicsFaultsMetric); faults > 0) {
        std::fprintf(stderr, "warning: %.0f episodes ended by a physics fault\n", faults);
      }
      if (!json_paths.empty()) outputs.Write(json_paths[k], hrc::ToJson(r));
      std::string rows = hrc::ToCsv(r);
      csv += csv.empty() ? rows : rows.substr(rows.find('\n') + 1);
      results.push_back(std::move(r));
    }
    if (!csv_path.empty()) outputs.Write(csv_path, csv);
    std::cout << hrc::MarkdownTable(results);
    if (tracked) {
      std::vector<hrc::IntentCurve> curves;
      for (const hrc::EvalResult& r : results) {
        std::cout << "\nGoal inference, " << r.policy << " (every control tick):\n\n"
                  << hrc::IntentAccuracyMarkdown(r);
        hrc::IntentCurve c{r.policy, {}, {}, {}};
        for (int b = 0; b < hrc::kIntentWalkBins; ++b) {
          const hrc::IntentBin& x = r.intent[b];
          if (x.ticks == 0) continue;
          c.seconds.push_back((b + 0.5) * hrc::kIntentBinS);
          c.top1.push_back(x.top1_rate());
          c.posterior.push_back(x.mean_posterior());
        }
        curves.push_back(std::move(c));
      }
      if (!intent_png.empty()) {
        hrc_app::WriteStaged(&outputs, intent_png, [&](const std::string& png) {
          hrc::PlotIntentAccuracy(curves, png, "Goal inference of the tracked human");
        });
      }
      std::vector<hrc::CalibrationCurve> calibration;
      for (const hrc::EvalResult& r : results) {
        std::cout << "\nGoal-filter calibration, " << r.policy << " (every control tick):\n\n"
                  << hrc::CalibrationMarkdown(r);
        hrc::CalibrationCurve c{r.policy, {}, {}, {}};
        for (const hrc::ProbabilityBin& x : r.calibration.zone) {
          if (x.count) c.reliability.push_back({x.predicted / x.count, double(x.hits) / x.count});
        }
        for (const hrc::TimeBin& x : r.calibration.arrival) {
          if (x.count) c.arrival.push_back({x.predicted / x.count, x.observed / x.count});
        }
        for (const hrc::TimeBin& x : r.calibration.departure) {
          if (x.count) c.departure.push_back({x.predicted / x.count, x.observed / x.count});
        }
        calibration.push_back(std::move(c));
      }
      if (!calibration_png.empty()) {
        hrc_app::WriteStaged(&outputs, calibration_png, [&](const std::string& png) {
          hrc::PlotCalibration(calibration, png, "Calibration of the goal filter");
        });
      }
    }
    outputs.Commit();
    return 0;
  });
}
