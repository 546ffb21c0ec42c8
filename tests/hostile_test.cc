// Hostile and careless input to the apps (docs/apps.md, "Exit codes"): every case is refused with
// one clear line naming the file, key or value and the rule, a documented exit code, and no partial
// output left behind; runs are never mixed up or lost.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app_runner.h"
#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/env/observation.h"
#include "hrc/learner/ppo.h"
#include "slow_clients.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using hrc_test::ExpectFailure;

// "(N floats)": the width of `mode`'s layout as the checkpoint refusals name it
std::string Floats(hrc::PerceptionMode mode) {
  std::string out = "(";  // (appended: GCC 12 warns falsely on "(" + std::string&&)
  out += std::to_string(hrc::ObsDim(mode));
  out += " floats)";
  return out;
}
using hrc_test::ExpectNoWork;
using hrc_test::kExitBadInput;
using hrc_test::kExitBusy;
using hrc_test::kExitIoFault;
using hrc_test::kTinyRun;
using hrc_test::OnSmallDisk;
using hrc_test::Outcome;
using hrc_test::RunApp;
using hrc_test::RunCommand;
using hrc_test::Slurp;
using hrc_test::Temp;
using hrc_test::TmpfsAvailable;
using hrc_test::WithoutWallTimes;

// a fresh folder for one test
std::string Fresh(const std::string& name) { return hrc_test::FreshFolder("hostile_" + name); }

// No test here depends on the machine's speed: "refused before the work" is checked by what the
// app did not print (ExpectNoWork), a hang by ctest's TIMEOUT, and a promised deadline against
// the time the same app takes to start and refuse a bad value on this machine now (StartupS).

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// the embedded cell with `from` replaced by `to`, written to a temporary file
std::string CellWith(const std::string& name, const std::string& from, const std::string& to) {
  std::string xml = Slurp(std::string(HRC_SOURCE_DIR) + "/mjcf/cell.xml");
  size_t at = xml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  xml.replace(at, from.size(), to);
  return Temp(name, xml);
}

// --- command line -------------------------------------------------------------------------

TEST(HostileTest, NegativeAndOversizedSeedsAreRefused) {
  for (const char* app :
       {"hrc_eval", "hrc_sweep --policy greedy --sweep ssm.v_human=1:2:1",
        "hrc_train --out /nonexistent/x", "hrc_render --out /tmp/x.mp4", "hrc_bench"}) {
    ExpectFailure(std::string(app) + " --seed -1", kExitBadInput,
                  {"--seed", "expected an integer in [0, 18446744073709551615]", "'-1'"});
  }
  ExpectFailure("hrc_eval --seed 99999999999999999999", kExitBadInput,
                {"--seed", "'99999999999999999999'"});
  ExpectFailure("hrc_eval --seed 12abc", kExitBadInput, {"--seed", "'12abc'"});
}

TEST(HostileTest, CommandLineErrorsExitWithTwo) {
  ExpectFailure("hrc_eval --no-such-flag", kExitBadInput, {"--no-such-flag"});
  ExpectFailure("hrc_eval --episodes 0", kExitBadInput, {"--episodes", "not in range"});
  ExpectFailure("hrc_sweep --policy greedy", kExitBadInput, {"--sweep", "required"});
  ExpectFailure("hrc_eval --policy nosuch", kExitBadInput, {"--policy 'nosuch'", "unknown"});
  ExpectFailure("hrc_eval --bless", kExitBadInput, {"--bless", "--baseline"});
}

TEST(HostileTest, PerceptionAndTraceMismatchesExitWithTwo) {
  // an oracle checkpoint under the tracked layout
  ExpectFailure("hrc_eval --policy " HRC_SOURCE_DIR
                "/docs/runs/proactive --set perception.mode=tracked --episodes 1",
                kExitBadInput,
                {"trained on observation layout 'oracle' " + Floats(hrc::PerceptionMode::kOracle),
                 "perception.mode=oracle"});
  // and under the seed layout (the thesis's observation)
  ExpectFailure("hrc_eval --policy " HRC_SOURCE_DIR
                "/docs/runs/proactive --set perception.mode=seed --episodes 1",
                kExitBadInput,
                {"trained on observation layout 'oracle' " + Floats(hrc::PerceptionMode::kOracle) +
                     ", this run uses 'seed' " + Floats(hrc::PerceptionMode::kSeed),
                 "perception.mode=oracle"});
  ExpectFailure("hrc_eval --intent-png x.png --policy greedy --episodes 1", kExitBadInput,
                {"--intent-png", "perception.mode=tracked"});
  ExpectFailure("hrc_eval --calibration-png x.png --policy greedy --episodes 1", kExitBadInput,
                {"--calibration-png", "perception.mode=tracked"});
  ExpectFailure(
      "hrc_eval --policy greedy --set human.source=trace --set "
      "human.trace=/no/such/trace.csv --episodes 1",
      kExitBadInput, {"human.trace", "/no/such/trace.csv"});
}

// --- config -------------------------------------------------------------------------------

TEST(HostileTest, ConfigThatIsAFolderIsRefused) {
  std::string dir = Fresh("config_dir");
  ExpectFailure("hrc_eval --config " + dir, kExitBadInput,
                {dir + ": cannot read config file", "directory"});
}

TEST(HostileTest, DuplicateYamlKeysAndSectionsAreRefused) {
  std::string keys = Temp("dup_keys.yaml", "ssm:\n  v_human: 1.6\n  v_human: 2.4\n");
  ExpectFailure("hrc_eval --config " + keys, kExitBadInput,
                {keys + ": line 3: duplicate key 'ssm.v_human'", "first given at line 2"});
  std::string sections =
      Temp("dup_sections.yaml",
           "ssm:\n  v_human: 1.6\nenv:\n  time_limit_min: 30\nssm:\n  slow_margin: 0.3\n");
  ExpectFailure("hrc_eval --config " + sections, kExitBadInput,
                {sections + ": line 5: duplicate key 'ssm'", "first given at line 1"});
}

// --- MJCF ---------------------------------------------------------------------------------

TEST(HostileTest, TimestepsOutsideTheRangeAreRefusedBeforeAnyEpisode) {
  for (const char* dt : {"0", "-0.004", "nan", "0.5", "1e-9"}) {
    std::string path = CellWith(std::string("dt_") + dt + ".xml", "timestep=\"0.004\"",
                                std::string("timestep=\"") + dt + "\"");
    ExpectNoWork(ExpectFailure("hrc_eval --episodes 2 --set env.mjcf=" + path, kExitBadInput,
                               {path + ": option timestep=", "is outside [0.0005, 0.01] s"}));
  }
}

TEST(HostileTest, TimestepMustDivideTheControlTick) {
  std::string path = CellWith("dt_3ms.xml", "timestep=\"0.004\"", "timestep=\"0.003\"");
  ExpectFailure("hrc_eval --episodes 2 --set env.mjcf=" + path, kExitBadInput,
                {path + ": option timestep=0.003 must divide env.control_dt=0.02"});
}

TEST(HostileTest, UnverifiedIntegratorIsRefused) {
  std::string path = CellWith("rk4.xml", "integrator=\"Euler\"", "integrator=\"RK4\"");
  ExpectFailure("hrc_eval --set env.mjcf=" + path, kExitBadInput,
                {path + ": option integrator must be Euler or implicit", "got RK4"});
}

// --- checkpoints --------------------------------------------------------------------------

// writes a checkpoint of an untrained default-size network with parameter 0 set to `value`
std::string CheckpointWithWeight(const std::string& name, float value) {
  hrc::Config config = hrc::LoadConfig("", {});
  hrc::PpoTrainer trainer(config.learner, hrc::ObsDim(hrc::PerceptionMode::kOracle),
                          hrc::DefaultCell()->num_actions(), 1);
  std::vector<float> p = trainer.Parameters();
  p[0] = value;
  trainer.SetParameters(p);
  std::string path = testing::TempDir() + "/" + name;
  trainer.Save(path, nullptr);
  return path;
}

TEST(HostileTest, NanWeightsAreRefusedAtLoadWithManyThreads) {
  std::string nan = CheckpointWithWeight("nan.pt", std::nanf(""));
  std::string inf = CheckpointWithWeight("inf.pt", INFINITY);
  for (const std::string& ckpt : {nan, inf}) {
    ExpectFailure("hrc_eval --policy " + ckpt + " --episodes 3 --threads 2", kExitBadInput,
                  {ckpt + ": parameter '", "holds NaN or Inf values"});
    ExpectFailure("hrc_sweep --policy " + ckpt +
                      " --sweep ssm.v_human=1:2:1 --episodes 2 "
                      "--threads 2",
                  kExitBadInput, {ckpt + ": parameter '", "NaN or Inf"});
  }
  // the same network with finite weights evaluates
  std::string fine = CheckpointWithWeight("finite.pt", 0.5f);
  Outcome o =
      RunApp("hrc_eval --policy " + fine + " --episodes 2 --threads 2 --set env.time_limit_min=2");
  EXPECT_EQ(o.status, 0) << o.output;
}

TEST(HostileTest, DamagedCheckpointsAreRefused) {
  std::string good = CheckpointWithWeight("good.pt", 0.5f);
  std::string bytes = Slurp(good);
  ASSERT_GT(bytes.size(), 4096u);
  // 64 flipped bytes in the middle (the weights) and, separately, at the end (the zip index)
  for (size_t at : {bytes.size() / 2, bytes.size() - 100}) {
    std::string damaged = bytes;
    for (size_t k = 0; k < 64; ++k) damaged[at + k - 32] ^= 0x5a;
    std::string path = testing::TempDir() + "/flipped_" + std::to_string(at) + ".pt";
    std::ofstream(path, std::ios::binary) << damaged;
    Outcome o = ExpectFailure("hrc_eval --policy " + path, kExitBadInput, {path + ": "});
    EXPECT_TRUE(o.output.find("checksum mismatch") != std::string::npos ||
                o.output.find("corrupt") != std::string::npos)
        << o.output;
  }
  std::string truncated = testing::TempDir() + "/truncated.pt";
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  ExpectFailure("hrc_eval --policy " + truncated, kExitBadInput, {truncated + ": ", "corrupt"});
  ExpectFailure("hrc_eval --policy " + Fresh("empty_run"), kExitBadInput,
                {"checkpoint.pt: cannot read checkpoint"});
}

TEST(HostileTest, CheckpointWithoutRunStateCannotBeResumed) {
  std::string dir = Fresh("no_run_state");
  fs::copy_file(CheckpointWithWeight("plain.pt", 0.5f), dir + "/checkpoint.pt");
  ExpectFailure("hrc_train --resume " + dir, kExitBadInput,
                {dir + "/checkpoint.pt: holds no run state", "not resumed"});
}

TEST(HostileTest, JsonStaysValidForAnyPolicyPath) {
  // a run folder whose name needs escaping in JSON
  std::string dir = Fresh("json") + "/we\"ird\\name";
  fs::create_directories(dir);
  fs::copy_file(CheckpointWithWeight("json.pt", 0.5f), dir + "/checkpoint.pt");
  std::string json = testing::TempDir() + "/weird.json";
  Outcome o = RunApp("hrc_eval --episodes 1 --set env.time_limit_min=1 --policy '" + dir +
                     "' --json " + json);
  ASSERT_EQ(o.status, 0) << o.output;
  nlohmann::json j = nlohmann::json::parse(Slurp(json));  // throws if invalid
  EXPECT_EQ(j["policy"], dir);
  EXPECT_EQ(j["metrics"]["success_rate"], 0.0);
}

// --- run folders --------------------------------------------------------------------------

TEST(HostileTest, ExistingRunIsNotOverwrittenWithoutForce) {
  std::string dir = Fresh("existing") + "/run";
  ASSERT_EQ(RunApp("hrc_train --steps 64 --out " + dir + kTinyRun).status, 0);
  std::string checkpoint = Slurp(dir + "/checkpoint.pt");
  ExpectFailure("hrc_train --steps 64 --out " + dir + kTinyRun, kExitBadInput,
                {"--out " + dir + ": holds a run already", "--resume " + dir, "--force"});
  EXPECT_EQ(Slurp(dir + "/checkpoint.pt"), checkpoint);  // untouched
  // --force replaces the whole run: the old evaluation does not stay beside the new policy
  std::ofstream(dir + "/eval.md") << "old";
  std::ofstream(dir + "/eval.trained.json") << "{}";
  Outcome o = RunApp("hrc_train --steps 64 --force --seed 7 --out " + dir + kTinyRun);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_FALSE(fs::exists(dir + "/eval.md"));
  EXPECT_FALSE(fs::exists(dir + "/eval.trained.json"));
  EXPECT_NE(Slurp(dir + "/checkpoint.pt"), checkpoint);
  EXPECT_NE(Slurp(dir + "/run.yaml").find("seed: 7"), std::string::npos);
}

TEST(HostileTest, OutIntoAFolderThatIsNotARunIsRefused) {
  std::string dir = Fresh("not_a_run");
  std::ofstream(dir + "/thesis.tex") << "mine";
  for (const char* force : {"", " --force"}) {
    ExpectFailure("hrc_train --steps 64 --out " + dir + force + kTinyRun, kExitBadInput,
                  {"--out " + dir + ": exists and is not a run folder", "thesis.tex"});
  }
  EXPECT_EQ(Slurp(dir + "/thesis.tex"), "mine");
}

TEST(HostileTest, SecondWriterOfARunFolderIsRefused) {
  std::string dir = Fresh("locked");
  ASSERT_EQ(RunApp("hrc_train --steps 64 --out " + dir + "/run" + kTinyRun).status, 0);
  // this process holds the run's lock, as a running hrc_train would
  hrc::FileLock lock(dir + "/run/.lock", "test");
  ExpectFailure("hrc_train --steps 128 --resume " + dir + "/run --quiet", kExitBusy,
                {"run folder " + dir + "/run is in use by another process"});
  ExpectFailure("hrc_train --steps 64 --force --out " + dir + "/run" + kTinyRun, kExitBusy,
                {"is in use by another process"});
  EXPECT_TRUE(fs::exists(dir + "/run/checkpoint.pt"));
}

TEST(HostileTest, FlagsThatWouldChangeAResumedRunAreRefused) {
  std::string dir = Fresh("resume_flags") + "/run";
  ASSERT_EQ(RunApp("hrc_train --steps 64 --out " + dir + kTinyRun).status, 0);
  std::string config = Temp("other.yaml", "ssm:\n  v_human: 2.0\n");
  for (const std::string& flag :
       {std::string("--envs 4"), std::string("--seed 3"), std::string("--set ssm.v_human=2"),
        "--config " + config, std::string("--out x"), std::string("--force")}) {
    ExpectFailure("hrc_train --resume " + dir + " " + flag, kExitBadInput,
                  {flag.substr(0, flag.find(' ')) + " cannot be given with --resume"});
  }
}

TEST(HostileTest, EditedRunConfigIsRefusedOnResume) {
  std::string dir = Fresh("edited") + "/run";
  ASSERT_EQ(RunApp("hrc_train --steps 64 --out " + dir + kTinyRun).status, 0);
  std::string yaml = Slurp(dir + "/config.yaml");
  size_t at = yaml.find("n_steps: 32");
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, 11, "n_steps: 64");
  std::ofstream(dir + "/config.yaml") << yaml;
  std::string metrics = Slurp(dir + "/metrics.csv");
  ExpectFailure(
      "hrc_train --resume " + dir + " --steps 256", kExitBadInput,
      {dir + "/config.yaml: key 'learner.n_steps' is 64", "checkpoint was trained with 32"});
  EXPECT_EQ(Slurp(dir + "/metrics.csv"), metrics);  // no rows lost
}

TEST(HostileTest, StepBudgetBelowOneUpdateIsRefused) {
  // 2 envs x 32 steps: an update is 64 steps
  const std::string dir = Fresh("below_update") + "/run";
  ExpectFailure("hrc_train --steps 40 --out " + dir + kTinyRun, kExitBadInput,
                {"--steps 40 (learner.total_steps): below one PPO update of 64 steps",
                 "learner.n_steps 32 x 2 environments", "give at least 64"});
  EXPECT_FALSE(fs::exists(dir));  // refused before the run folder
}

TEST(HostileTest, StepBudgetIsStoredAndChecked) {
  std::string dir = Fresh("budget") + "/run";
  ASSERT_EQ(RunApp("hrc_train --steps 64 --out " + dir + kTinyRun).status, 0);
  std::string yaml = Slurp(dir + "/config.yaml");
  EXPECT_NE(yaml.find("total_steps: 64"), std::string::npos) << yaml;
  // a resume without --steps keeps the stored budget (not the default 1.3M)
  Outcome o = RunApp("hrc_train --resume " + dir + " --quiet --no-eval");
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find(": 64 steps"), std::string::npos) << o.output;
  ExpectFailure("hrc_train --resume " + dir + " --steps 32 --no-eval", kExitBadInput,
                {"--steps 32 (learner.total_steps): below one PPO update of 64 steps"});
  // a budget that is no multiple of an update runs whole updates: resuming it is no refusal
  ASSERT_EQ(RunApp("hrc_train --resume " + dir + " --steps 100 --quiet --no-eval").status, 0);
  EXPECT_NE(Slurp(dir + "/config.yaml").find("total_steps: 100"), std::string::npos);
  // extending stores the new budget
  ASSERT_EQ(RunApp("hrc_train --resume " + dir + " --steps 128 --quiet --no-eval").status, 0);
  EXPECT_NE(Slurp(dir + "/config.yaml").find("total_steps: 128"), std::string::npos);
}

// starts an app in the background; returns its pid
pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

int Lines(const std::string& path) {
  std::string text = Slurp(path);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(HostileTest, KilledAndResumedRunGivesTheUninterruptedMetrics) {
  const std::string base = Fresh("killed");
  const std::vector<std::string> options = {"--steps",   "8192",
                                            "--envs",    "2",
                                            "--quiet",   "--no-eval",
                                            "--threads", "2",
                                            "--set",     "learner.n_steps=256",
                                            "--set",     "learner.hidden=16",
                                            "--set",     "learner.checkpoint_every=3",
                                            "--set",     "env.time_limit_min=3",
                                            "--set",     "learner.imitation_rounds=0"};
  auto args = [&](const std::string& out) {
    std::vector<std::string> a = {std::string(HRC_BINARY_DIR) + "/hrc_train", "--out", out};
    a.insert(a.end(), options.begin(), options.end());
    return a;
  };
  std::string flags;
  for (const std::string& o : options) flags += " " + o;
  ASSERT_EQ(RunApp("hrc_train --out " + base + "/whole" + flags).status, 0);

  // the same run, killed (SIGKILL) after its 5th of 16 updates, between checkpoints
  pid_t pid = Spawn(args(base + "/killed"));
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (Lines(base + "/killed/metrics.csv") < 1 + 5 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed";
  ASSERT_LT(Lines(base + "/killed/metrics.csv"), 1 + 16) << "killed too late";
  // a damaged metrics line is no obstacle: the checkpoint holds the metrics up to itself
  std::string metrics = Slurp(base + "/killed/metrics.csv");
  size_t row2 = metrics.find('\n', metrics.find('\n') + 1) + 1;
  metrics.replace(row2, metrics.find('\n', row2) - row2, "garbage,not,a,row");
  std::ofstream(base + "/killed/metrics.csv") << metrics;

  Outcome resumed = RunApp("hrc_train --resume " + base + "/killed --quiet --no-eval");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("rewritten from the checkpoint"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(WithoutWallTimes(Slurp(base + "/killed/metrics.csv")),
            WithoutWallTimes(Slurp(base + "/whole/metrics.csv")));
  EXPECT_EQ(Lines(base + "/killed/metrics.csv"), 1 + 16);
}

// --- output paths and full disks ----------------------------------------------------------

TEST(HostileTest, UnwritableOutputsAreRefusedBeforeTheWork) {
  std::string dir = Fresh("outputs");
  std::string file = Temp("a_file", "x");  // a file cannot hold a folder
  const std::string bad = file + "/sub/out";
  // refused before the work: no episode, sweep point, update or benchmark ran (each would
  // print its progress or its wall time), whatever the machine's speed
  ExpectNoWork(ExpectFailure("hrc_eval --episodes 2 --csv " + bad + ".csv", kExitIoFault,
                             {"--csv " + bad + ".csv: cannot create its folder"}));
  ExpectNoWork(ExpectFailure("hrc_eval --episodes 2 --json " + bad + ".json", kExitIoFault,
                             {"--json " + bad + ".json"}));
  ExpectNoWork(ExpectFailure(
      "hrc_sweep --policy greedy --sweep ssm.v_human=0.8:1.6:0.8 --episodes 1 --csv " + bad +
          ".csv",
      kExitIoFault, {"--csv " + bad + ".csv"}));
  ExpectNoWork(ExpectFailure(
      "hrc_sweep --policy greedy --sweep ssm.v_human=0.8:1.6:0.8 --episodes 1 --png " + bad +
          ".png",
      kExitIoFault, {"--png " + bad + ".png"}));
  ExpectNoWork(ExpectFailure("hrc_train --out " + bad + kTinyRun, kExitIoFault, {"--out " + bad}));
  EXPECT_FALSE(fs::exists(file + "/sub"));
  ExpectNoWork(ExpectFailure("hrc_bench --json " + bad + ".json", kExitIoFault, {"--json " + bad}));
  // a folder where a file belongs; nothing is left behind
  ExpectFailure("hrc_render --policy greedy --out " + dir, kExitIoFault,
                {"--out " + dir + ": is a directory"});
  EXPECT_FALSE(fs::exists(dir + ".part"));
  ExpectFailure("hrc_eval --episodes 2 --csv " + dir, kExitIoFault, {"is a directory"});
  // missing folders of an output are created
  Outcome o =
      RunApp("hrc_eval --episodes 1 --set env.time_limit_min=1 --csv " + dir + "/new/deeper/x.csv");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_TRUE(fs::exists(dir + "/new/deeper/x.csv"));
}

TEST(HostileTest, FullDiskFailsCleanlyAndLeavesNoPartialFile) {
  if (!TmpfsAvailable()) GTEST_SKIP() << "no private tmpfs mounts here (unshare -rm)";
  const std::string dir = Fresh("full_disk") + "/mnt";
  // the disk is full before the evaluation writes its JSON
  Outcome eval = OnSmallDisk(dir, 64,
                             "(dd if=/dev/zero of=" + dir + "/fill bs=4k 2>/dev/null; true) && " +
                                 HRC_BINARY_DIR +
                                 "/hrc_eval --episodes 2 --set "
                                 "env.time_limit_min=1 --json " +
                                 dir + "/eval.json");
  EXPECT_EQ(eval.status, kExitIoFault) << eval.output;
  EXPECT_NE(
      eval.output.find("error: " + dir + "/eval.json: cannot write (No space left on device)"),
      std::string::npos)
      << eval.output;
  std::string listing = eval.output.substr(eval.output.find("LISTING"));
  EXPECT_EQ(listing.find("eval.json"), std::string::npos) << listing;  // no 0-byte file, no .tmp

  // the run folder fills up when the first checkpoint is written
  Outcome train = OnSmallDisk(
      dir, 256,
      std::string(HRC_BINARY_DIR) + "/hrc_train --steps 64 --out " + dir + "/run" + kTinyRun);
  EXPECT_EQ(train.status, kExitIoFault) << train.output;
  EXPECT_NE(train.output.find("error: " + dir + "/run/checkpoint.pt: cannot write (No space left"),
            std::string::npos)
      << train.output;
  listing = train.output.substr(train.output.find("LISTING"));
  EXPECT_EQ(listing.find("checkpoint.pt"), std::string::npos) << listing;
}

// --- special files, links, binary input ---------------------------------------------------

// a FIFO (named pipe) nobody writes to: opening it for reading would block forever
std::string Fifo(const std::string& name) {
  const std::string path = Fresh("fifo_" + name) + "/" + name;
  EXPECT_EQ(mkfifo(path.c_str(), 0644), 0);
  return path;
}

TEST(HostileTest, FifosAreRefusedForEveryInputWithoutBlocking) {
  const std::string fifo = Fifo("input");
  const std::string kind = "a FIFO (named pipe), not a regular file";
  ExpectFailure("hrc_eval --config " + fifo, kExitBadInput,
                {fifo + ": cannot read config file (" + kind + ")"});
  ExpectFailure("hrc_eval --episodes 1 --policy " + fifo, kExitBadInput,
                {fifo + ": cannot read checkpoint (" + kind + ")"});
  ExpectFailure("hrc_eval --episodes 1 --set human.source=trace --set human.trace=" + fifo,
                kExitBadInput, {"human.trace: " + fifo, kind});
  ExpectFailure("hrc_eval --episodes 1 --set env.mjcf=" + fifo, kExitBadInput,
                {fifo + ": cannot read MJCF file (" + kind + ")"});
  ExpectFailure("hrc_eval --baseline " + fifo, kExitBadInput,
                {fifo + ": cannot read baseline file (" + kind + ")"});
  ExpectFailure("hrc_frontier --replot " + fifo, kExitBadInput, {"--replot " + fifo, kind});
  ExpectFailure("hrc_train --steps 64 --out " + Fresh("fifo_train") + "/run" + kTinyRun +
                    " --set learner.imitation_rounds=1 --set learner.imitation_teacher=" + fifo,
                kExitBadInput, {fifo, kind});
  ExpectFailure("hrc_serve --port 0 --policy " + fifo, kExitBadInput, {fifo, kind});
  ExpectFailure(
      "hrc_serve --port 0 --policy " HRC_SOURCE_DIR "/docs/runs/proactive --token-file " + fifo,
      kExitBadInput, {"--token-file", kind});
  // a device is no file either
  ExpectFailure("hrc_eval --config /dev/zero", kExitBadInput,
                {"/dev/zero: cannot read config file (a character device, not a regular file)"});
}

TEST(HostileTest, SymlinkLoopsAreBadInputInOurWords) {
  const std::string dir = Fresh("loop");
  fs::create_symlink(dir + "/b", dir + "/a");
  fs::create_symlink(dir + "/a", dir + "/b");
  const std::string loop = dir + "/a";
  const std::string words = "(a loop of symbolic links: the link never reaches a file)";
  ExpectFailure("hrc_eval --config " + loop, kExitBadInput,
                {loop + ": cannot read config file " + words});
  ExpectFailure("hrc_eval --episodes 1 --policy " + loop, kExitBadInput,
                {loop + ": cannot read checkpoint " + words});
  ExpectFailure("hrc_eval --episodes 1 --set env.mjcf=" + loop, kExitBadInput, {loop, words});
  Outcome o = ExpectFailure("hrc_serve --port 0 --policy " + loop, kExitBadInput, {loop, words});
  EXPECT_EQ(o.output.find("filesystem error"), std::string::npos) << o.output;
}

TEST(HostileTest, BinaryInputIsEchoedEscapedAndCutShort) {
  std::string bytes = "ssm:\n  v_human: ";
  for (int i = 0; i < 20000; ++i) bytes += static_cast<char>((i * 37 + 11) % 256);
  const std::string path = Temp("binary.yaml", bytes);
  Outcome o = ExpectFailure("hrc_eval --config " + path, kExitBadInput, {path});
  EXPECT_LT(o.output.size(), 1200u) << o.output.size();
  // printable ASCII (or UTF-8) only, one line
  for (size_t i = 0; i + 1 < o.output.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(o.output[i]);
    EXPECT_TRUE(c >= 0x20 && c != 0x7f) << "byte " << int(c) << " at " << i;
  }
  // an unknown key made of control bytes and invalid UTF-8
  o = ExpectFailure(std::string("hrc_eval --set \"$(printf 'ssm.v\\001\\377\\033[31m=1')\""),
                    kExitBadInput, {"unknown key 'ssm.v\\x01\\xff\\x1b[31m'"});
}

// --- MJCF ---------------------------------------------------------------------------------

TEST(HostileTest, LayoutSitesMustBeFiniteAndOverTheFloor) {
  const std::string nan =
      CellWith("nan_site.xml", "<site name=\"human_feeder_a\" pos=\"0 -0.75 0\"/>",
               "<site name=\"human_feeder_a\" pos=\"nan -0.75 0\"/>");
  ExpectFailure("hrc_eval --episodes 1 --set env.mjcf=" + nan, kExitBadInput,
                {nan, "site 'human_feeder_a' at (nan", "its coordinates must be finite numbers"});
  const std::string far =
      CellWith("far_site.xml", "<site name=\"robot_feeder_a\" pos=\"0 -0.32 0.85\"/>",
               "<site name=\"robot_feeder_a\" pos=\"40 -0.32 0.85\"/>");
  ExpectFailure("hrc_eval --episodes 1 --set env.mjcf=" + far, kExitBadInput,
                {"site 'robot_feeder_a' at (", "lies outside the floor (geom 'floor': x in ["});
}

TEST(HostileTest, ModelsTooLargeAreRefusedBeforeParsing) {
  std::string xml = Slurp(std::string(HRC_SOURCE_DIR) + "/mjcf/cell.xml");
  // 30,000 extra geoms (MuJoCo would take minutes; the limit is 20,000 elements)
  std::string geoms;
  for (int i = 0; i < 30000; ++i) {
    geoms += "<geom type=\"sphere\" size=\"0.01\" pos=\"0 0 " + std::to_string(i) + "\"/>\n";
  }
  std::string many = xml;
  many.insert(many.find("<worldbody>") + 11, "\n" + geoms);
  const std::string many_path = Temp("many_geoms.xml", many);
  ExpectFailure("hrc_eval --episodes 1 --set env.mjcf=" + many_path, kExitBadInput,
                {many_path + ": over 20000 XML elements", "not loaded"});
  // a file over 4 MiB (a comment that long is no model)
  std::string big = xml + "<!-- " + std::string(size_t(5) << 20, 'x') + " -->\n";
  const std::string big_path = Temp("big.xml", big);
  ExpectFailure("hrc_eval --episodes 1 --set env.mjcf=" + big_path, kExitBadInput,
                {big_path + ": cannot read MJCF file (", "over the limit of 4194304)"});
}

// --- config -------------------------------------------------------------------------------

TEST(HostileTest, TraceWithoutTraceSourceIsRefused) {
  const std::string trace = std::string(HRC_SOURCE_DIR) + "/docs/traces/fast_restocker_10min.csv";
  ExpectFailure("hrc_eval --episodes 1 --set human.trace=" + trace, kExitBadInput,
                {"key 'human.trace' is set", "but human.source is fsm", "human.source=trace"});
}

// --- the rendezvous -----------------------------------------------------------------------

int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

// a program on a loopback port that is no rendezvous store: it answers every connection with
// garbage, or accepts and stays silent; it runs until destroyed
class FakePeer {
 public:
  enum Mode { kGarbage, kSilent };
  explicit FakePeer(Mode mode) : mode_(mode) {
    listener_ = socket(AF_INET, SOCK_STREAM, 0);
    const int on = 1;
    setsockopt(listener_, SOL_SOCKET, SO_REUSEADDR, &on, sizeof(on));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    listen(listener_, 16);
    socklen_t len = sizeof(addr);
    getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { Serve(); });
  }
  ~FakePeer() {
    stop_ = true;
    thread_.join();
    for (int fd : clients_) close(fd);
    close(listener_);
  }
  int port() const { return port_; }

 private:
  void Serve() {
    const std::string garbage(4096, '\xff');
    while (!stop_) {
      pollfd p{listener_, POLLIN, 0};
      if (poll(&p, 1, 20) > 0) {
        const int fd = accept(listener_, nullptr, nullptr);
        if (fd >= 0) clients_.push_back(fd);
      }
      if (mode_ == kGarbage) {
        for (int fd : clients_)
          send(fd, garbage.data(), garbage.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      }
    }
  }
  Mode mode_;
  int listener_ = -1, port_ = 0;
  std::vector<int> clients_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// hrc_train as one rank of a two-rank run at `port`, with a rendezvous timeout of 3 s
Outcome RankAt(int rank, int port, const std::string& name) {
  return RunCommand("WORLD_SIZE=2 RANK=" + std::to_string(rank) +
                    " MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " timeout 60 " +
                    HRC_BINARY_DIR + "/hrc_train --steps 64 --out " + Fresh(name) + "/run" +
                    kTinyRun + " --set distributed.timeout_s=3");
}

// Seconds hrc_train takes, on this machine now (loaded or sanitized), to start, load its config
// and refuse a bad value: the part of a rank's wall time that is not the rendezvous.
double StartupS() {
  const auto t0 = std::chrono::steady_clock::now();
  RunApp("hrc_train --steps 64 --out " + Fresh("startup") + "/run" + kTinyRun +
         " --set distributed.timeout_s=-1");
  return SecondsSince(t0);
}

// one error line naming `words`, exit 3, within the timeout (3 s) and the documented 2 s margin
// after the app's start (measured twice just after, with three times the slower as slack)
void ExpectRendezvousFailure(const Outcome& o, double seconds,
                             std::initializer_list<std::string> words) {
  EXPECT_EQ(o.status, kExitIoFault) << o.output;
  EXPECT_LT(seconds, 3 + 2 + 3 * std::max(StartupS(), StartupS())) << o.output;
  for (const std::string& w : words) EXPECT_NE(o.output.find(w), std::string::npos) << o.output;
  EXPECT_EQ(std::count(o.output.begin(), o.output.end(), '\n'), 1) << o.output;  // no glog
  EXPECT_EQ(o.output.rfind("error: distributed: rank ", 0), 0u) << o.output;
}

TEST(HostileTest, RendezvousPeerThatSendsGarbageEndsTheRankCleanly) {
  FakePeer peer(FakePeer::kGarbage);
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome o = RankAt(1, peer.port(), "peer_garbage");
  ExpectRendezvousFailure(
      o, SecondsSince(t0),
      {"rank 1 of 2: the rendezvous at 127.0.0.1:" + std::to_string(peer.port()),
       "not the rendezvous store's protocol"});
}

TEST(HostileTest, RendezvousPeerThatNeverAnswersEndsWithinTheTimeout) {
  FakePeer peer(FakePeer::kSilent);
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome o = RankAt(1, peer.port(), "peer_silent");
  ExpectRendezvousFailure(o, SecondsSince(t0),
                          {"did not complete within 3 s (distributed.timeout_s)",
                           "accepts connections but does not answer as a rendezvous store"});
}

TEST(HostileTest, RankStartedAloneEndsWithinTheTimeout) {
  for (int rank : {0, 1}) {
    const int port = FreePort();
    const auto t0 = std::chrono::steady_clock::now();
    const Outcome o = RankAt(rank, port, "alone_" + std::to_string(rank));
    ExpectRendezvousFailure(o, SecondsSince(t0),
                            {"did not complete within 3 s",
                             rank == 0 ? "not every rank joined" : "nothing listens there"});
  }
}

TEST(HostileTest, RendezvousPortHeldByAnotherProgramIsNamed) {
  FakePeer holder(FakePeer::kSilent);
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome o = RankAt(0, holder.port(), "port_taken");
  // named at once, not after the timeout: the message is the port check's, which runs first
  ExpectRendezvousFailure(
      o, SecondsSince(t0),
      {"port " + std::to_string(holder.port()) + " is in use by another program on this machine"});
}

TEST(HostileTest, MalformedLaunchVariablesAreBadInput) {
  const std::string train = std::string(HRC_BINARY_DIR) + "/hrc_train --steps 64 --out " +
                            Fresh("launch") + "/run" + kTinyRun;
  for (const auto& [vars, words] : std::vector<std::pair<std::string, std::string>>{
           {"WORLD_SIZE=two", "WORLD_SIZE='two': expected an integer in [1, 65536]"},
           {"WORLD_SIZE=2 RANK=2 MASTER_ADDR=127.0.0.1", "RANK='2': expected an integer in [0, 1]"},
           {"WORLD_SIZE=2 RANK=1 MASTER_ADDR=127.0.0.1 MASTER_PORT=70000",
            "MASTER_PORT='70000': expected an integer in [1, 65535]"},
           {"RANK=1", "RANK is set but WORLD_SIZE is not"}}) {
    const Outcome o = RunCommand(vars + " " + train);
    EXPECT_EQ(o.status, kExitBadInput) << vars << "\n" << o.output;
    EXPECT_NE(o.output.find(words), std::string::npos) << o.output;
  }
}

// --- hrc_serve ----------------------------------------------------------------------------

// hrc_serve started in the background on a free loopback port, stopped (SIGTERM) when destroyed
class Serve {
 public:
  explicit Serve(const std::vector<std::string>& extra) {
    port_ = FreePort();
    std::vector<std::string> args = {std::string(HRC_BINARY_DIR) + "/hrc_serve", "--port",
                                     std::to_string(port_)};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = Spawn(args);
    httplib::Client c = Client();
    const auto t0 = std::chrono::steady_clock::now();
    while (SecondsSince(t0) < 60) {
      // up once it answers (401: it asks for its token)
      if (auto r = c.Get("/v1/health"); r && (r->status == 200 || r->status == 401)) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ADD_FAILURE() << "hrc_serve did not come up";
  }
  ~Serve() {
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_tcp_nodelay(true);
    c.set_read_timeout(30, 0);
    return c;
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }

 private:
  int port_ = 0;
  pid_t pid_ = -1;
};

// a raw loopback connection to `port` (-1 if it cannot connect)
int Connect(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

std::string ActBody() { return RunApp("hrc_serve --example-request").output; }

// the value of a gauge or counter line `name` in /v1/metrics (-1 if it is not there)
double Metric(httplib::Client& c, const std::string& name) {
  auto r = c.Get("/v1/metrics");
  if (!r || r->status != 200) return -1;
  const size_t at = r->body.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stod(r->body.substr(at + name.size() + 2));
}

// waits until `ready` holds, asking again every 20 ms; false if it never did within the guard
// (a hang, not a speed: the guard is minutes)
template <class Ready>
bool WaitFor(Ready ready) {
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!ready()) {
    if (std::chrono::steady_clock::now() > guard) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

TEST(HostileTest, SlowClientsDoNotDelayTheController) {
  // 64 dribblers each hold a connection for the whole read timeout (60 s here, longer than the
  // test): while they all do, the controller's health check and 300 act requests are answered,
  // so none waited for a dribbler (the 5 ms p99 target is hrc_bench --serve-load --serve-slow 64's)
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--read-timeout", "60"});
  const std::string act = ActBody();
  hrc_app::SlowClients dribblers(serve.port(), 64);
  httplib::Client controller = serve.Client();
  ASSERT_TRUE(WaitFor([&] { return Metric(controller, "hrc_connections") >= 65; }))
      << "the dribblers never all connected";
  auto health = controller.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  for (int i = 0; i < 300; ++i) {
    auto r = controller.Post("/v1/act", act, "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
  }
  // every dribbler still holds its connection: the answers did not wait for one to go
  EXPECT_EQ(dribblers.drops(), 0);
  EXPECT_GE(Metric(controller, "hrc_connections"), 65);
}

TEST(HostileTest, ARequestThatArrivesTooSlowlyGets408) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--read-timeout", "0.5"});
  const int fd = Connect(serve.port());
  ASSERT_GE(fd, 0);
  const std::string head = "POST /v1/act HTTP/1.1\r\nHost: x\r\nContent-Length: 50\r\n\r\n{";
  ASSERT_EQ(send(fd, head.data(), head.size(), MSG_NOSIGNAL), ssize_t(head.size()));
  const auto t0 = std::chrono::steady_clock::now();
  std::string reply;
  char buf[4096];
  ssize_t n;
  // the server answers 408 and closes the connection (a server that never did would leave recv
  // blocked: the socket gives up after 120 s)
  timeval guard{120, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &guard, sizeof(guard));
  while ((n = recv(fd, buf, sizeof(buf), 0)) > 0) reply.append(buf, n);
  close(fd);
  EXPECT_GE(SecondsSince(t0), 0.4);  // not before the deadline
  EXPECT_EQ(reply.rfind("HTTP/1.1 408", 0), 0u) << reply;
  EXPECT_NE(reply.find("request not received whole within 0.5 s"), std::string::npos) << reply;
}

TEST(HostileTest, ConnectionsBeyondTheLimitGet503) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--max-connections", "2"});
  // asks for the health until the answer has `status` (the server counts a connection once its
  // thread runs, and a closed one once that thread sees it close: no fixed wait is enough on a
  // loaded machine); the deadline only guards against a hang
  httplib::Client c = serve.Client();
  auto health_until = [&](int status) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    httplib::Result r = c.Get("/v1/health");
    while ((!r || r->status != status) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      r = c.Get("/v1/health");
    }
    return r;
  };
  // two idle connections hold the limit; a third client is answered at once and closed
  const int a = Connect(serve.port()), b = Connect(serve.port());
  auto r = health_until(503);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503);
  EXPECT_NE(r->body.find("2 connections are open (--max-connections)"), std::string::npos)
      << r->body;
  close(a);
  close(b);
  r = health_until(200);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
}

TEST(HostileTest, NumbersAndBodiesThatMakeNoSenseGetOurWords) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive"});
  httplib::Client c = serve.Client();
  nlohmann::json act = nlohmann::json::parse(ActBody());
  const std::string body = act.dump();
  // a number no double holds
  auto r = c.Post("/v1/act", "{\"state\": {\"rail_position\": [1e400]}, \"action_mask\": []}",
                  "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
  EXPECT_NE(r->body.find("a number outside the range of a double"), std::string::npos) << r->body;
  EXPECT_EQ(r->body.find("json.exception"), std::string::npos) << r->body;
  // a form-encoded body, small or over httplib's own 8 KiB form limit: the type is refused
  for (size_t size : {size_t(100), size_t(10000)}) {
    r = c.Post("/v1/act", std::string(size, 'a'), "application/x-www-form-urlencoded");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 415) << size << " " << r->body;
    EXPECT_NE(r->body.find("send the body as application/json"), std::string::npos) << r->body;
  }
  // over --max-body: says which limit
  r = c.Post("/v1/act", std::string(70000, ' '), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  EXPECT_NE(r->body.find("over the limit of 65536 bytes (--max-body)"), std::string::npos);
  // and a good request still works
  r = c.Post("/v1/act", body, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
}

TEST(HostileTest, ReloadOfAFifoIsRefusedAndTheServerLives) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--threads", "2"});
  const std::string fifo = Fifo("reload");
  httplib::Client c = serve.Client();
  for (int i = 0; i < 8; ++i) {
    auto r = c.Post("/v1/reload", nlohmann::json{{"policy", fifo}}.dump(), "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 422);
    EXPECT_NE(r->body.find("reload refused, still serving proactive@"), std::string::npos);
    EXPECT_NE(r->body.find("a FIFO (named pipe), not a regular file"), std::string::npos)
        << r->body;
  }
  auto health = c.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(HostileTest, TicksThatMakeNoSenseAreRefused) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/tracked"});
  httplib::Client c = serve.Client();
  nlohmann::json track = nlohmann::json::parse(
      RunApp("hrc_serve --set perception.mode=tracked --example-track").output);
  const double t = track["start"]["t"].get<double>();
  const nlohmann::json position = track["start"]["position"];
  nlohmann::json start = {{"session", "s"}, {"start", track["start"]}};
  auto post = [&](const nlohmann::json& j) {
    auto r = c.Post("/v1/track", j.dump(), "application/json");
    EXPECT_TRUE(r);
    return r ? std::make_pair(r->status, r->body) : std::make_pair(0, std::string());
  };
  ASSERT_EQ(post(start).first, 200);
  // a tick at the session's own time
  auto [same, same_body] = post({{"session", "s"}, {"ticks", {{{"t", t}}}}});
  EXPECT_EQ(same, 422);
  EXPECT_NE(same_body.find("not after the session's time"), std::string::npos) << same_body;
  // a metre in a nanosecond
  const double x = position[0].get<double>(), y = position[1].get<double>();
  nlohmann::json jump = {
      {"session", "s"},
      {"ticks", {{{"t", t + 0.02}, {"arrived", {{{"t", t + 1e-9}, {"position", {x + 1.0, y}}}}}}}}};
  auto [fast, fast_body] = post(jump);
  EXPECT_EQ(fast, 422);
  EXPECT_NE(fast_body.find("faster than a human (perception.max_speed 5 m/s"), std::string::npos)
      << fast_body;
  // the same measurement time twice
  nlohmann::json twice = {
      {"session", "s"},
      {"ticks",
       {{{"t", t + 0.02},
         {"arrived",
          {{{"t", t + 0.01}, {"position", {x, y}}}, {{"t", t + 0.01}, {"position", {x, y}}}}}}}}};
  auto [dup, dup_body] = post(twice);
  EXPECT_EQ(dup, 422);
  EXPECT_NE(dup_body.find("not after the latest measurement"), std::string::npos) << dup_body;
  // all or nothing: the session still takes a good tick
  nlohmann::json good = {
      {"session", "s"},
      {"ticks",
       {{{"t", t + 0.02}, {"arrived", {{{"t", t + 0.01}, {"position", {x + 0.01, y}}}}}}}}};
  EXPECT_EQ(post(good).first, 200);
}

// --- hrc_serve: HTTP/1.1 framing, limits before the body, auth first (RFC 9112) -------------

// sends `bytes` on a new loopback connection to `port`, then reads until the server closes it
// (a server that never did would leave recv blocked: the socket gives up after 120 s)
std::string Exchange(int port, const std::string& bytes) {
  const int fd = Connect(port);
  if (fd < 0) return "no connection";
  timeval guard{120, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &guard, sizeof(guard));
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &guard, sizeof(guard));
  size_t at = 0;
  while (at < bytes.size()) {
    const ssize_t n = send(fd, bytes.data() + at, bytes.size() - at, MSG_NOSIGNAL);
    if (n <= 0) break;  // the server answered and closed before the end
    at += static_cast<size_t>(n);
  }
  std::string reply;
  char buf[4096];
  ssize_t n;
  while ((n = recv(fd, buf, sizeof(buf), 0)) > 0) reply.append(buf, static_cast<size_t>(n));
  close(fd);
  return reply;
}

// the number of responses in what a connection received
int Responses(const std::string& reply) {
  int n = 0;
  for (size_t at = reply.find("HTTP/1.1 "); at != std::string::npos;
       at = reply.find("HTTP/1.1 ", at + 1)) {
    if (at == 0 || reply[at - 1] == '\n') ++n;
  }
  return n;
}

int Status(const std::string& reply) {
  return reply.rfind("HTTP/1.1 ", 0) == 0 ? std::atoi(reply.c_str() + 9) : 0;
}

// a request line and headers ("Host" included), then `rest` (more headers, a blank line, a body)
std::string Request(const std::string& line, const std::string& rest) {
  return line + "\r\nHost: test\r\n" + rest;
}

TEST(HostileTest, MalformedFramingGetsOneAnswerAndTheConnectionCloses) {
  // a long read timeout: a server that waited for bytes would answer 408 after a minute, not
  // the status each case expects
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--read-timeout", "60"});
  const std::string act = ActBody();
  const std::string header_mb = "X-Big: " + std::string(1 << 20, 'a') + "\r\n";
  struct Case {
    std::string name, bytes;
    int status;
    std::string words;
  };
  const std::vector<Case> cases = {
      {"malformed request line, header lines after it",
       "GARBAGE\r\nHost: x\r\nX-A: b\r\nConnection: close\r\n\r\n", 400, "malformed request"},
      {"a 1 MB header field", Request("GET /v1/health HTTP/1.1", header_mb + "\r\n"), 431,
       "header fields over the limit of 16384 bytes"},
      {"two different lengths",
       Request("POST /v1/act HTTP/1.1", "Content-Length: 2\r\nContent-Length: 5\r\n\r\n{}"), 400,
       "Content-Length"},
      {"the same length twice",
       Request("POST /v1/act HTTP/1.1", "Content-Length: 2\r\nContent-Length: 2\r\n\r\n{}"), 400,
       "Content-Length given 2 times"},
      {"the same length as a list",
       Request("POST /v1/act HTTP/1.1", "Content-Length: 2, 2\r\n\r\n{}"), 400,
       "Content-Length given as a list"},
      {"length beside chunked",
       Request("POST /v1/act HTTP/1.1",
               "Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n"),
       400, "framing"},
      {"chunked beside length",
       Request("POST /v1/act HTTP/1.1",
               "Transfer-Encoding: chunked\r\nContent-Length: 2\r\n\r\n2\r\n{}\r\n0\r\n\r\n"),
       400, "framing"},
      {"a negative length", Request("POST /v1/act HTTP/1.1", "Content-Length: -5\r\n\r\n"), 400,
       "Content-Length must be one decimal number"},
      {"a length that is not a number",
       Request("POST /v1/act HTTP/1.1", "Content-Length: abc\r\n\r\n"), 400,
       "Content-Length must be one decimal number"},
      {"a length past 2^64",
       Request("POST /v1/act HTTP/1.1", "Content-Length: 99999999999999999999999\r\n\r\n"), 400,
       "Content-Length must be one decimal number"},
      {"a negative chunk size",
       Request("POST /v1/act HTTP/1.1", "Transfer-Encoding: chunked\r\n\r\n-5\r\nhello\r\n"), 400,
       "malformed chunked body"},
      {"a coding other than chunked",
       Request("POST /v1/act HTTP/1.1", "Transfer-Encoding: gzip, chunked\r\n\r\n0\r\n\r\n"), 501,
       "only chunked"},
      {"a POST without a length", Request("POST /v1/act HTTP/1.1", "\r\n"), 411,
       "needs a Content-Length"},
      {"no Host", "GET /v1/health HTTP/1.1\r\n\r\n", 400, "exactly one Host"},
  };
  for (const Case& k : cases) {
    const std::string reply = Exchange(serve.port(), k.bytes);
    EXPECT_EQ(Status(reply), k.status) << k.name << ":\n" << reply.substr(0, 400);
    EXPECT_EQ(Responses(reply), 1) << k.name << ":\n" << reply.substr(0, 400);
    EXPECT_NE(reply.find(k.words), std::string::npos) << k.name << ":\n" << reply.substr(0, 400);
    if (k.status != 411) {
      EXPECT_NE(reply.find("Connection: close"), std::string::npos) << k.name;
    }
  }
  // the server serves on: a good request on a keep-alive connection, then a malformed one on the
  // same connection gets one answer and the connection closes
  const std::string good = Request("POST /v1/act HTTP/1.1",
                                   "Content-Type: application/json\r\n"
                                   "Content-Length: " +
                                       std::to_string(act.size()) + "\r\n\r\n" + act);
  const std::string both = Exchange(serve.port(), good + "BAD LINE\r\nX: y\r\n\r\n" + good);
  EXPECT_EQ(Status(both), 200) << both.substr(0, 400);
  EXPECT_EQ(Responses(both), 2) << both;
  EXPECT_NE(both.find("HTTP/1.1 400"), std::string::npos) << both;
}

TEST(HostileTest, MethodsAndPathsAreJudgedOnTheHeadersTokenFirst) {
  const std::string token = Temp("token", "s3cret-token\n");
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--read-timeout", "60",
               "--token-file", token});
  // (each asks the server to close after its answer: Exchange reads until it does)
  const std::string auth = "Authorization: Bearer s3cret-token\r\nConnection: close\r\n";
  // without the token, every method on every path is 401 first, the body never read (a
  // declared 100 MB that never comes)
  for (const char* line : {"GET /v1/health HTTP/1.1", "DELETE /v1/act HTTP/1.1",
                           "GET /nothing HTTP/1.1", "PUT /v1/reload HTTP/1.1"}) {
    const std::string reply = Exchange(serve.port(), Request(line, "Connection: close\r\n\r\n"));
    EXPECT_EQ(Status(reply), 401) << line << ":\n" << reply;
    EXPECT_NE(reply.find("WWW-Authenticate: Bearer"), std::string::npos) << reply;
  }
  std::string reply =
      Exchange(serve.port(), Request("POST /v1/act HTTP/1.1", "Content-Length: 100000000\r\n\r\n"));
  EXPECT_EQ(Status(reply), 401) << reply;
  // with it: unknown paths 404, other methods 405 with Allow, a body-less PUT at once
  reply = Exchange(serve.port(), Request("GET /nothing HTTP/1.1", auth + "\r\n"));
  EXPECT_EQ(Status(reply), 404) << reply;
  reply = Exchange(serve.port(), Request("PUT /v1/act HTTP/1.1", auth + "\r\n"));
  EXPECT_EQ(Status(reply), 405) << reply;
  EXPECT_NE(reply.find("Allow: POST"), std::string::npos) << reply;
  reply = Exchange(serve.port(), Request("DELETE /v1/health HTTP/1.1", auth + "\r\n"));
  EXPECT_EQ(Status(reply), 405) << reply;
  EXPECT_NE(reply.find("Allow: GET"), std::string::npos) << reply;
  // a declared length over --max-body: 413 at once, the body never sent
  reply = Exchange(serve.port(),
                   Request("POST /v1/act HTTP/1.1", auth + "Content-Length: 100000000\r\n\r\n"));
  EXPECT_EQ(Status(reply), 413) << reply;
  EXPECT_NE(reply.find("over the limit of 65536 bytes (--max-body)"), std::string::npos) << reply;
  // a chunked body over the limit: 413 as it streams
  std::string chunked =
      Request("POST /v1/act HTTP/1.1", auth + "Transfer-Encoding: chunked\r\n\r\n");
  for (int i = 0; i < 40; ++i) chunked += "1000\r\n" + std::string(4096, ' ') + "\r\n";
  reply = Exchange(serve.port(), chunked);
  EXPECT_EQ(Status(reply), 413) << reply.substr(0, 400);
  // the KServe v2 health endpoints, with the token
  httplib::Client c = serve.Client();
  httplib::Headers h = {{"Authorization", "Bearer s3cret-token"}};
  auto live = c.Get("/v2/health/live", h);
  ASSERT_TRUE(live);
  EXPECT_EQ(live->status, 200);
  EXPECT_EQ(nlohmann::json::parse(live->body)["live"], true);
  auto ready = c.Get("/v2/health/ready", h);
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  EXPECT_EQ(nlohmann::json::parse(ready->body)["ready"], true);
}

// the peak resident memory of process `pid` (VmHWM), bytes
long PeakResidentBytes(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6)) * 1024;
  }
  return -1;
}

TEST(HostileTest, ManyLargeChunkedBodiesKeepTheServerMemoryBounded) {
  // 16 clients stream 64 MB chunked bodies at once, half without the token (401 on the headers)
  // and half with it (413 once 1 MiB has arrived): the server's peak memory grows by at most
  // (connections x max body) and a margin, where buffering them would take a gigabyte
  const std::string token = Temp("token_mem", "mem-token\n");
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive", "--read-timeout", "60",
               "--token-file", token, "--max-body", "1048576"});
  httplib::Client c = serve.Client();
  ASSERT_EQ(c.Get("/v1/health", {{"Authorization", "Bearer mem-token"}})->status, 200);
  const long before = PeakResidentBytes(serve.pid());
  ASSERT_GT(before, 0);
  constexpr int kClients = 16;
  constexpr size_t kChunk = 1 << 20;
  constexpr int kChunks = 64;
  std::vector<int> status(kClients, 0);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      const int fd = Connect(serve.port());
      if (fd < 0) return;
      timeval guard{120, 0};
      setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &guard, sizeof(guard));
      setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &guard, sizeof(guard));
      std::string head = "POST /v1/act HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n";
      if (i % 2 == 1) head += "Authorization: Bearer mem-token\r\n";
      head += "\r\n";
      send(fd, head.data(), head.size(), MSG_NOSIGNAL);
      char size_line[32];
      std::snprintf(size_line, sizeof(size_line), "%zx\r\n", kChunk);
      const std::string chunk = size_line + std::string(kChunk, ' ') + "\r\n";
      // sends until the answer arrives (or the server closes)
      for (int k = 0; k < kChunks; ++k) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 0) > 0) break;
        if (send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL) <= 0) break;
      }
      char buf[512];
      const ssize_t n = recv(fd, buf, sizeof(buf) - 1, 0);
      if (n > 0) status[i] = Status(std::string(buf, static_cast<size_t>(n)));
      close(fd);
    });
  }
  for (std::thread& t : clients) t.join();
  const long growth = PeakResidentBytes(serve.pid()) - before;
  std::printf("server peak resident memory: %ld MiB before, grew by %ld MiB\n", before >> 20,
              growth >> 20);
#ifndef __SANITIZE_ADDRESS__
  EXPECT_LT(growth, long(kClients) * long(2 << 20) + long(64 << 20))
      << "peak resident memory grew by " << growth / (1 << 20) << " MiB";
#else
  // AddressSanitizer keeps freed memory in quarantine (256 MB): the bound is the plain build's
  std::printf("(not checked under AddressSanitizer, whose quarantine holds freed memory)\n");
#endif
  for (int i = 0; i < kClients; ++i) {
    // an answer lost to a reset connection reads as 0; one that arrived is the right one
    if (status[i] != 0) {
      EXPECT_EQ(status[i], i % 2 == 1 ? 413 : 401) << "client " << i;
    }
  }
  EXPECT_GT(std::count(status.begin(), status.end(), 401), 0);
  EXPECT_GT(std::count(status.begin(), status.end(), 413), 0);
  ASSERT_EQ(c.Get("/v1/health", {{"Authorization", "Bearer mem-token"}})->status, 200);
}

TEST(HostileTest, JsonBodiesWithADuplicateKeyAreRefused) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive"});
  httplib::Client c = serve.Client();
  const nlohmann::json act = nlohmann::json::parse(ActBody());
  const std::string state = act["state"].dump(), mask = act["action_mask"].dump();
  // the state twice (a gateway keeping the first would see another request than the policy)
  auto r =
      c.Post("/v1/act",
             "{\"state\": " + state + ", \"action_mask\": " + mask + ", \"state\": " + state + "}",
             "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("field 'state': given twice"), std::string::npos) << r->body;
  // a field of the state twice
  std::string inner = state;
  inner.insert(1, "\"rail_position\": [0.0], ");
  r = c.Post("/v1/act", "{\"state\": " + inner + ", \"action_mask\": " + mask + "}",
             "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("field 'state.rail_position': given twice"), std::string::npos) << r->body;
  // the reload body too
  r = c.Post("/v1/reload", "{\"policy\": \"a\", \"policy\": \"b\"}", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("field 'policy': given twice"), std::string::npos) << r->body;
}

TEST(HostileTest, TheOpenApiDocumentIsServedAndPrinted) {
  Serve serve({"--policy", HRC_SOURCE_DIR "/docs/runs/proactive"});
  httplib::Client c = serve.Client();
  auto r = c.Get("/v1/openapi.json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  nlohmann::json served = nlohmann::json::parse(r->body);
  nlohmann::json printed = nlohmann::json::parse(RunApp("hrc_serve --openapi").output);
  EXPECT_EQ(served["openapi"], "3.1.0");
  EXPECT_NE(served["info"]["version"].get<std::string>().find("proactive@"), std::string::npos);
  // the same document but for the policy's name
  served["info"].erase("version");
  printed["info"].erase("version");
  EXPECT_EQ(served, printed);
  // every field of the observation table is in the cell state's schema
  const nlohmann::json& cell = served["components"]["schemas"]["CellState"]["properties"];
  for (const hrc::ObsField& f : hrc::ObservationTable(hrc::PerceptionMode::kOracle)) {
    ASSERT_TRUE(cell.contains(f.name)) << f.name;
    EXPECT_EQ(cell[f.name]["maxItems"], f.size) << f.name;
  }
}

}  // namespace
