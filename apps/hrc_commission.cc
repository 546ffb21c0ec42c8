// hrc_commission: measures the robot's protective stop on the dynamic twin (ISO 10218-1 Annex B)
// at several speeds, with each payload, in a short and a long extension, and writes the stopping
// table the speed-dependent SSM reads (ssm.model=iso15066_speed, ssm.stopping_table).
#include <chrono>
#include <cstdio>
#include <iostream>

#include "app_common.h"
#include "hrc/eval/commission.h"
#include "hrc/render/plot.h"
#include "hrc/twin/ssm.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Measure the protective stop on the dynamic twin per payload, extension, axis and speed "
      "(ISO 10218-1 Annex B): stopping time and distance of the TCP and of the worst point of the "
      "arm, as CSV (the table ssm.stopping_table reads), Markdown and PNG."};
  hrc_app::CommonOptions common;
  std::vector<double> speeds = {100.0 / 3, 200.0 / 3, 100};
  double rest_mm = 5;
  std::string csv_path, md_path, png_path;
  app.add_option("--speeds", speeds,
                 "speeds in % of the axes' limits (robot.rail_vmax, "
                 "robot.joint_vmax), e.g. --speeds 33 66 100")
      ->check(CLI::Range(0.1, 100.0))
      ->take_all();
  app.add_option("--rest-mm", rest_mm,
                 "the arm is at rest once no point strays farther than this from where it stops "
                 "(mm; the servos' ringing below it is not counted)")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  app.add_option("--csv", csv_path, "write the stopping table (the CSV ssm.stopping_table reads)");
  app.add_option("--md", md_path, "write the stopping table as Markdown");
  app.add_option("--png", png_path, "plot stopping distance and time against speed per payload");
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    hrc::Config config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, config)) return 0;
    hrc_app::RequireGnuplot(png_path);
    hrc::CheckEnvironment(config);  // the cell fits the config
    // every output is checked before the work starts
    if (!csv_path.empty()) hrc::PrepareOutputFile("--csv", csv_path);
    if (!md_path.empty()) hrc::PrepareOutputFile("--md", md_path);
    if (!png_path.empty()) hrc::PrepareOutputFile("--png", png_path);
    hrc::CommissionSettings settings;
    settings.speed_shares.clear();
    for (double s : speeds) settings.speed_shares.push_back(s / 100);
    settings.rest_distance = rest_mm / 1000;

    auto start = std::chrono::steady_clock::now();
    std::vector<hrc::StopMeasurement> rows =
        hrc::MeasureStopping(config, settings, [](int done, int total) {
          if (done % 8 == 0 || done == total) std::fprintf(stderr, "\r%d / %d stops", done, total);
          if (done == total) std::fprintf(stderr, "\n");
        });
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "%zu stops (dynamic, ssm.t_stop %g s) in %.1f s wall\n", rows.size(),
                 config.ssm.t_stop, wall);

    const std::string table = hrc::StoppingMarkdown(rows);
    // the conservative fit the speed-dependent SSM takes from the table
    const hrc::StoppingModel fit = hrc::FitStopping(rows, "the measured table");
    std::string summary = "\n| payload | kg | T_s (s) | S_s per m/s (s) |\n|---|---|---|---|\n";
    for (hrc::Payload p : hrc::kPayloads) {
      const int i = hrc::PayloadIndex(p);
      char line[160];
      std::snprintf(line, sizeof line, "| %s | %g | %.3f | %.3f |\n", hrc::PayloadName(p),
                    hrc::PayloadMass(config.process, p), fit.time_s[i],
                    fit.distance_per_speed_s[i]);
      summary += line;
    }
    std::cout << table << summary;
    // the outputs are committed together: a stopping table a config reads is never replaced
    // without the rest
    hrc::OutputSet outputs;
    if (!csv_path.empty()) outputs.Write(csv_path, hrc::StoppingCsv(rows));
    if (!md_path.empty()) outputs.Write(md_path, table + summary);
    if (!png_path.empty()) {
      hrc_app::WriteStaged(&outputs, png_path, [&](const std::string& png) {
        hrc::PlotStopping(rows, png,
                          "Protective stop on the dynamic twin (worst over axes and extensions)");
      });
    }
    outputs.Commit();
    for (const std::string& path : outputs.targets()) {
      std::fprintf(stderr, "wrote %s\n", path.c_str());
    }
    return 0;
  });
}
