// The outputs of the apps under failure, through the real binaries (docs/apps.md, "Exit codes"):
// a command's outputs are replaced together (all, or none), a training run that failed before
// its first checkpoint stays continuable, and every refusal the config decides comes before any
// folder or file is made. Full disks are private tmpfs mounts (unshare -rm); no test waits on
// the clock.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "app_runner.h"

namespace {

namespace fs = std::filesystem;
using hrc_test::ExpectFailure;
using hrc_test::ExpectNoWork;
using hrc_test::kExitBadInput;
using hrc_test::kExitIoFault;
using hrc_test::kTinyRun;
using hrc_test::OnSmallDisk;
using hrc_test::Outcome;
using hrc_test::RunApp;
using hrc_test::RunCommand;
using hrc_test::Slurp;
using hrc_test::TmpfsAvailable;
using hrc_test::WithoutWallTimes;

// a fresh folder for one test
std::string Fresh(const std::string& name) {
  return hrc_test::FreshFolder("hostile_outputs_" + name);
}

// writes `text` to `path`; returns `path`
std::string Put(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// the names in folder `dir`, sorted, space-separated ("" if it is missing)
std::string Listing(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : " ") + n;
  return s;
}

// a short evaluation episode
const std::string kShortEpisode = " --episodes 1 --set env.time_limit_min=1";

// the commissioned masses and their stopping table (measured with ssm.t_stop 0.25)
const std::string kCommissioned =
    " --config " HRC_SOURCE_DIR "/configs/commission.yaml --set ssm.stopping_table=" HRC_SOURCE_DIR
    "/configs/stopping/default.csv";

const std::string kBin = HRC_BINARY_DIR;

// `command` run on a full disk at `dir` (a small tmpfs filled up first)
Outcome OnFullDisk(const std::string& dir, const std::string& command) {
  return OnSmallDisk(dir, 64,
                     "(dd if=/dev/zero of=" + dir + "/fill bs=4k 2>/dev/null; true) && " + command);
}

// what `dir` held after OnSmallDisk, as its listing (names, space-separated)
std::string ListingAfter(const Outcome& o) {
  const size_t at = o.output.find("LISTING\n");
  if (at == std::string::npos) return "(no listing)";
  std::string names = o.output.substr(at + 8);
  for (char& c : names) c = c == '\n' ? ' ' : c;
  while (!names.empty() && names.back() == ' ') names.pop_back();
  return names;
}

// --- all outputs replaced, or none --------------------------------------------------------

TEST(HostileOutputsTest, EvalReplacesItsJsonAndCsvTogether) {
  const std::string dir = Fresh("eval_both");
  Put(dir + "/a.json", "old a");
  Put(dir + "/b.csv", "old b");
  Outcome o =
      RunApp("hrc_eval" + kShortEpisode + " --json " + dir + "/a.json --csv " + dir + "/b.csv");
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(Slurp(dir + "/a.json").find("\"policy\": \"greedy\""), std::string::npos);
  EXPECT_EQ(Slurp(dir + "/b.csv").rfind("policy,", 0), 0u) << Slurp(dir + "/b.csv");
  EXPECT_EQ(Listing(dir), "a.json b.csv");  // no temporary file left
}

TEST(HostileOutputsTest, EvalWhoseCsvDiskIsFullKeepsItsOldJson) {
  if (!TmpfsAvailable()) GTEST_SKIP() << "no private tmpfs mounts here (unshare -rm)";
  const std::string dir = Fresh("eval_full");
  const std::string json = Put(dir + "/a.json", "old a");
  const std::string full = dir + "/mnt";
  Outcome o = OnFullDisk(
      full, kBin + "/hrc_eval" + kShortEpisode + " --json " + json + " --csv " + full + "/b.csv");
  EXPECT_EQ(o.status, kExitIoFault) << o.output;
  EXPECT_NE(o.output.find("error: " + full + "/b.csv: cannot write (No space left on device)"),
            std::string::npos)
      << o.output;
  EXPECT_EQ(Slurp(json), "old a");  // the first output is not replaced without the second
  EXPECT_EQ(Listing(dir), "a.json mnt");
  EXPECT_EQ(ListingAfter(o), "fill");
}

TEST(HostileOutputsTest, CommissionKeepsTheTableAConfigReadsWhenAnotherOutputFails) {
  if (!TmpfsAvailable()) GTEST_SKIP() << "no private tmpfs mounts here (unshare -rm)";
  const std::string dir = Fresh("commission_full");
  const std::string table = Put(dir + "/table.csv", "old table");
  const std::string full = dir + "/mnt";
  Outcome o = OnFullDisk(
      full, kBin + "/hrc_commission --speeds 100 --csv " + table + " --md " + full + "/table.md");
  EXPECT_EQ(o.status, kExitIoFault) << o.output;
  EXPECT_NE(o.output.find("error: " + full + "/table.md: cannot write (No space left on device)"),
            std::string::npos)
      << o.output;
  EXPECT_EQ(Slurp(table), "old table");
  EXPECT_EQ(Listing(dir), "mnt table.csv");
  EXPECT_EQ(ListingAfter(o), "fill");
}

TEST(HostileOutputsTest, RenderKeepsTheVideoWhenTheTimelinePlotFails) {
  if (!TmpfsAvailable()) GTEST_SKIP() << "no private tmpfs mounts here (unshare -rm)";
  const std::string dir = Fresh("render_full");
  const std::string video = Put(dir + "/episode.mp4", "old video");
  const std::string trace = Put(dir + "/trace.csv", "old trace");
  const std::string full = dir + "/mnt";
  // gnuplot draws the timeline on the full disk, after the video and the trace are staged
  Outcome o =
      OnFullDisk(full, kBin + "/hrc_render --policy greedy --seed 1 --max-seconds 2 " +
                           "--width 160 --height 120 --set env.time_limit_min=1 --out " + video +
                           " --human-trace " + trace + " --timeline " + full + "/timeline.png");
  EXPECT_EQ(o.status, kExitIoFault) << o.output;
  EXPECT_NE(o.output.find("error: plot " + full + "/timeline.png: "), std::string::npos)
      << o.output;
  EXPECT_EQ(o.output.find("timeline.png.tmp"), std::string::npos) << o.output;  // our names
  EXPECT_EQ(Slurp(video), "old video");
  EXPECT_EQ(Slurp(trace), "old trace");
  EXPECT_EQ(Listing(dir), "episode.mp4 mnt trace.csv");
  EXPECT_EQ(ListingAfter(o), "fill");
}

TEST(HostileOutputsTest, SweepAndFrontierKeepTheirCsvWhenThePlotFails) {
  if (!TmpfsAvailable()) GTEST_SKIP() << "no private tmpfs mounts here (unshare -rm)";
  const std::string dir = Fresh("sweep_full");
  const std::string csv = Put(dir + "/rows.csv", "old rows");
  const std::string full = dir + "/mnt";
  for (const char* app : {"/hrc_sweep --policy greedy --sweep ssm.v_human=1.6:1.6:1",
                          "/hrc_frontier --point greedy"}) {
    Outcome o = OnFullDisk(
        full, kBin + app + kShortEpisode + " --csv " + csv + " --png " + full + "/plot.png");
    EXPECT_EQ(o.status, kExitIoFault) << app << "\n" << o.output;
    EXPECT_NE(o.output.find("error: plot " + full + "/plot.png: "), std::string::npos) << o.output;
    EXPECT_EQ(Slurp(csv), "old rows") << app;
    EXPECT_EQ(Listing(dir), "mnt rows.csv");
    EXPECT_EQ(ListingAfter(o), "fill");
  }
}

// --- a failed run stays continuable -------------------------------------------------------

// the lines of `output` between the lines BEGIN and END
std::string Between(const std::string& output) {
  const size_t begin = output.find("BEGIN\n");
  const size_t end = output.find("END\n");
  if (begin == std::string::npos || end == std::string::npos || end < begin) return "";
  return output.substr(begin + 6, end - begin - 6);
}

TEST(HostileOutputsTest, RunWhoseFirstCheckpointFailedResumesAsItStarted) {
  if (!TmpfsAvailable()) GTEST_SKIP() << "no private tmpfs mounts here (unshare -rm)";
  const std::string dir = Fresh("first_checkpoint");
  ASSERT_EQ(RunApp("hrc_train --steps 128 --out " + dir + "/whole" + kTinyRun).status, 0);
  const std::string disk = dir + "/mnt", run = disk + "/run";
  const std::string train = kBin + "/hrc_train";
  // the disk fills up at the first checkpoint; --out then says what --resume does, and once
  // there is room again --resume goes on
  Outcome o =
      OnSmallDisk(disk, 256,
                  train + " --steps 128 --out " + run + kTinyRun + "; echo FIRST=$?; ls " + run +
                      "; echo; " + train + " --steps 128 --out " + run + kTinyRun +
                      "; echo OUT=$?; " + "mount -o remount,size=16m " + disk + " && " + train +
                      " --resume " + run + " --quiet --no-eval; echo RESUME=$?; echo BEGIN; cat " +
                      run + "/metrics.csv; echo END; ls " + run);
  EXPECT_NE(o.output.find("error: " + run + "/checkpoint.pt: cannot write (No space left"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("FIRST=3\nconfig.yaml\nmetrics.csv\nrun.yaml\n"), std::string::npos)
      << o.output;
  const std::string refused = "error: --out " + run +
                              ": holds a run already (config.yaml, metrics.csv, run.yaml); "
                              "continue it with --resume " +
                              run;
  EXPECT_NE(o.output.find(refused), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("OUT=2\n"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("note: " + run + " holds no checkpoint"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("RESUME=0\n"), std::string::npos) << o.output;
  // the run goes on as the uninterrupted one did
  EXPECT_EQ(WithoutWallTimes(Between(o.output)),
            WithoutWallTimes(Slurp(dir + "/whole/metrics.csv")));
  EXPECT_NE(o.output.find("END\ncheckpoint.pt\nconfig.yaml\n"), std::string::npos) << o.output;
}

TEST(HostileOutputsTest, ResumeAndOutAgreeOnAFolderWithNoRunToResume) {
  const std::string dir = Fresh("no_run");
  // nothing there: --resume points at --out, which goes on
  ExpectFailure(
      "hrc_train --resume " + dir + "/none --quiet", kExitBadInput,
      {"--resume " + dir + "/none: no run to resume", "start one with --out " + dir + "/none"});
  EXPECT_FALSE(fs::exists(dir + "/none"));
  // the metrics of a run without its config or checkpoint: both say --force
  const std::string left = dir + "/left";
  fs::create_directories(left);
  Put(left + "/metrics.csv", "update,timesteps\n");
  ExpectFailure("hrc_train --resume " + left + " --quiet", kExitBadInput,
                {"no run to resume", "it holds metrics.csv",
                 "start the run anew with --out " + left + " --force"});
  ExpectFailure("hrc_train --steps 64 --out " + left + kTinyRun, kExitBadInput,
                {"--out " + left + ": holds the files of a run that cannot be resumed",
                 "replace them with --force"});
  Outcome o = RunApp("hrc_train --steps 64 --force --out " + left + kTinyRun);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_TRUE(fs::exists(left + "/checkpoint.pt"));
}

// --- refusals the config decides come before any folder or file ---------------------------

TEST(HostileOutputsTest, RandomizedStopRampWithAStoppingTableIsRefusedBeforeTheRunFolder) {
  const std::string dir = Fresh("t_stop_randomized");
  const std::string randomized =
      kCommissioned + " --set randomize.ssm.t_stop.min=0.2 --set randomize.ssm.t_stop.max=0.3";
  const std::initializer_list<std::string> words = {
      "config: key 'randomize.ssm.t_stop' draws the stop ramp per episode",
      "holds for the one ramp it was measured with"};
  ExpectNoWork(ExpectFailure("hrc_train --steps 64 --out " + dir + "/run" + kTinyRun + randomized,
                             kExitBadInput, words));
  ExpectNoWork(
      ExpectFailure("hrc_eval" + kShortEpisode + " --csv " + dir + "/new/x.csv" + randomized,
                    kExitBadInput, words));
  ExpectNoWork(ExpectFailure("hrc_sweep --policy greedy --sweep ssm.v_human=1.6:1.6:1" +
                                 kShortEpisode + " --csv " + dir + "/new/x.csv" + randomized,
                             kExitBadInput, words));
  ExpectNoWork(ExpectFailure("hrc_render --policy greedy --out " + dir + "/new/x.mp4" + randomized,
                             kExitBadInput, words));
  EXPECT_EQ(Listing(dir), "");  // no run folder, lock or output folder
}

TEST(HostileOutputsTest, InputTheCellOrTableRefusesComesBeforeAnyFolder) {
  const std::string dir = Fresh("late_refusals");
  // a stop ramp the table was not measured with: a table, not the config alone, decides it
  ExpectNoWork(ExpectFailure(
      "hrc_train --steps 64 --out " + dir + "/run" + kTinyRun + kCommissioned +
          " --set ssm.t_stop=0.5",
      kExitBadInput, {"measured with ssm.t_stop=0.25, but the episode's ssm.t_stop is 0.5"}));
  // a grid point whose ssm.t_stop the table does not fit: refused before the first point runs
  ExpectNoWork(ExpectFailure("hrc_sweep --policy greedy --sweep ssm.t_stop=0.25:0.5:0.25" +
                                 kShortEpisode + kCommissioned + " --csv " + dir + "/new/x.csv",
                             kExitBadInput, {"the episode's ssm.t_stop is 0.5"}));
  ExpectNoWork(ExpectFailure("hrc_frontier --point greedy --point greedy@ssm.t_stop=0.5" +
                                 kShortEpisode + kCommissioned + " --csv " + dir + "/new/x.csv",
                             kExitBadInput, {"the episode's ssm.t_stop is 0.5"}));
  // a cell whose timestep does not divide the control tick
  std::string xml = Slurp(std::string(HRC_SOURCE_DIR) + "/mjcf/cell.xml");
  const size_t at = xml.find("timestep=\"0.004\"");
  ASSERT_NE(at, std::string::npos);
  xml.replace(at, 16, "timestep=\"0.003\"");
  const std::string cell = Put(dir + "/../hostile_outputs_cell_3ms.xml", xml);
  ExpectNoWork(ExpectFailure(
      "hrc_train --steps 64 --out " + dir + "/run" + kTinyRun + " --set env.mjcf=" + cell,
      kExitBadInput, {"must divide env.control_dt=0.02"}));
  ExpectNoWork(ExpectFailure(
      "hrc_render --policy greedy --timeline-csv " + dir + "/new/t.csv --set env.mjcf=" + cell,
      kExitBadInput, {"must divide env.control_dt=0.02"}));
  // a planner on the goal filter's belief without the filter
  ExpectNoWork(ExpectFailure(
      "hrc_eval --policy belief" + kShortEpisode + " --csv " + dir + "/new/x.csv", kExitBadInput,
      {"--policy 'belief': plans on the goal filter's belief", "perception.mode=tracked"}));
  EXPECT_EQ(Listing(dir), "");  // no run folder, lock or output folder
}

}  // namespace
