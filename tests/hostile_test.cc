// Hostile and careless input to the apps (README "Exit codes"): every case is refused with one
// clear line naming the file, key or value and the rule, a documented exit code, and no partial
// output left behind; runs are never mixed up or lost.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include "hrc/config.h"
#include "hrc/file_io.h"
#include "hrc/observation.h"
#include "hrc/ppo.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using hrc_test::ExpectFailure;
using hrc_test::kExitBadInput;
using hrc_test::kExitBusy;
using hrc_test::kExitIoFault;
using hrc_test::Outcome;
using hrc_test::RunApp;
using hrc_test::RunCommand;
using hrc_test::Slurp;
using hrc_test::Temp;
using hrc_test::WithoutWallTimes;

// a fresh folder for one test
std::string Fresh(const std::string& name) {
  std::string dir = testing::TempDir() + "/hostile_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// a small, fast training run (2 envs x 32 steps per update)
const std::string kTinyRun =
    " --envs 2 --quiet --no-eval --set learner.n_steps=32 --set learner.hidden=16 "
    "--set learner.checkpoint_every=1 --set env.time_limit_min=3 "
    "--set learner.imitation_rounds=0";

// the embedded cell with `from` replaced by `to`, written to a temporary file
std::string CellWith(const std::string& name, const std::string& from, const std::string& to) {
  std::string xml = Slurp(std::string(HRC_SOURCE_DIR) + "/mjcf/cell.xml");
  size_t at = xml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  xml.replace(at, from.size(), to);
  return Temp(name, xml);
}

// whether a private mount namespace with a tmpfs can be made here (for the disk-full cases)
bool TmpfsAvailable() {
  return RunCommand("unshare -rm sh -c 'mount -t tmpfs none /mnt'").status == 0;
}

// runs `script` (sh) with `dir` mounted as a tmpfs of `kb` KiB in a private mount namespace,
// then lists what `dir` holds (the listing follows the line "LISTING")
Outcome OnSmallDisk(const std::string& dir, int kb, const std::string& script) {
  fs::create_directories(dir);
  return RunCommand("unshare -rm sh -c 'mount -t tmpfs -o size=" + std::to_string(kb) + "k none " +
                    dir + " && " + script + "; rc=$?; echo LISTING; ls -A " + dir + "; exit $rc'");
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
                {"trained on observation layout 'oracle' (63 floats)", "perception.mode=oracle"});
  ExpectFailure("hrc_eval --intent-png x.png --policy greedy --episodes 1", kExitBadInput,
                {"--intent-png", "perception.mode=tracked"});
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

TEST(HostileTest, TimestepsOutsideTheRangeAreRefusedQuickly) {
  for (const char* dt : {"0", "-0.004", "nan", "0.5", "1e-9"}) {
    std::string path = CellWith(std::string("dt_") + dt + ".xml", "timestep=\"0.004\"",
                                std::string("timestep=\"") + dt + "\"");
    auto start = std::chrono::steady_clock::now();
    ExpectFailure("hrc_eval --episodes 1000 --set env.mjcf=" + path, kExitBadInput,
                  {path + ": option timestep=", "is outside [0.0005, 0.01] s"});
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 20)
        << dt;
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
                          hrc::kNumActions, 1);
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
                {"--steps 32: below the 64 steps"});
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
  auto start = std::chrono::steady_clock::now();
  ExpectFailure("hrc_eval --episodes 100000 --csv " + bad + ".csv", kExitIoFault,
                {"--csv " + bad + ".csv: cannot create its folder"});
  ExpectFailure("hrc_eval --episodes 100000 --json " + bad + ".json", kExitIoFault,
                {"--json " + bad + ".json"});
  ExpectFailure(
      "hrc_sweep --policy greedy --sweep ssm.v_human=0.8:2.4:0.1 --episodes 100000 "
      "--csv " +
          bad + ".csv",
      kExitIoFault, {"--csv " + bad + ".csv"});
  ExpectFailure(
      "hrc_sweep --policy greedy --sweep ssm.v_human=0.8:2.4:0.1 --episodes 100000 "
      "--png " +
          bad + ".png",
      kExitIoFault, {"--png " + bad + ".png"});
  ExpectFailure("hrc_train --out " + bad + kTinyRun, kExitIoFault, {"--out " + bad});
  ExpectFailure("hrc_bench --json " + bad + ".json", kExitIoFault, {"--json " + bad});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30);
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

}  // namespace
