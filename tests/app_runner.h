// Runs the built apps from tests and checks how they fail: exit code and one clear message.
#ifndef HRC_TESTS_APP_RUNNER_H_
#define HRC_TESTS_APP_RUNNER_H_

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

namespace hrc_test {

// What a command did: its exit code (-1 if killed by a signal) and its output and errors.
struct Outcome {
  int status;
  std::string output;
};

// Runs a shell command, capturing its output and error.
inline Outcome RunCommand(const std::string& command) {
  std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  Outcome o{-1, ""};
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof(buf), p)) o.output.append(buf, n);
  int raw = pclose(p);
  o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return o;
}

// Runs one of our apps with `args` ("hrc_eval --policy greedy").
inline Outcome RunApp(const std::string& args) {
  return RunCommand(std::string(HRC_BINARY_DIR) + "/" + args);
}

// Returns metrics.csv text without its wall-time columns (collect_s, update_s, steps_per_s,
// comm_s: the last four), for comparing runs.
inline std::string WithoutWallTimes(const std::string& csv) {
  std::string out;
  size_t at = 0;
  while (at < csv.size()) {
    size_t end = csv.find('\n', at);
    if (end == std::string::npos) end = csv.size();
    std::string line = csv.substr(at, end - at);
    for (int k = 0; k < 4; ++k) line = line.substr(0, line.rfind(','));
    out += line + "\n";
    at = end + 1;
  }
  return out;
}

// Writes `text` to a file named `name` in the test's temporary folder; returns its path.
inline std::string Temp(const std::string& name, const std::string& text) {
  std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Returns the content of `path` ("" if missing).
inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Expects `args` to fail with exit code `code` and one error line holding every key word.
inline Outcome ExpectFailure(const std::string& args, int code,
                             std::initializer_list<std::string> words) {
  Outcome o = RunApp(args);
  EXPECT_EQ(o.status, code) << args << "\n" << o.output;
  for (const std::string& w : words) {
    EXPECT_NE(o.output.find(w), std::string::npos) << args << "\n" << o.output;
  }
  // one clear message: a single error line (MuJoCo may add one warning line)
  size_t lines = 0;
  for (char c : o.output) lines += c == '\n';
  EXPECT_LE(lines, 2u) << o.output;
  EXPECT_NE(o.output.find("error: "), std::string::npos) << o.output;
  return o;
}

// Expects that the app did no work before it failed: none of the lines the apps print as work
// goes on or ends ("N episodes in", "/ N episodes", "paired physics rounds", a metrics row, a
// stopping-table row).
inline void ExpectNoWork(const Outcome& o) {
  for (const char* work : {"episodes in", " episodes", "physics rounds", "update ", "stops"}) {
    EXPECT_EQ(o.output.find(work), std::string::npos) << "did work first:\n" << o.output;
  }
}

// Returns a fresh, empty folder below the test's temporary folder.
inline std::string FreshFolder(const std::string& name) {
  std::string dir = testing::TempDir() + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The options of a small, fast training run (2 envs x 32 steps per update).
inline const std::string kTinyRun =
    " --envs 2 --quiet --no-eval --set learner.n_steps=32 --set learner.hidden=16 "
    "--set learner.checkpoint_every=1 --set env.time_limit_min=3 "
    "--set learner.imitation_rounds=0";

// Whether a private mount namespace with a tmpfs can be made here (for the disk-full cases).
inline bool TmpfsAvailable() {
  return RunCommand("unshare -rm sh -c 'mount -t tmpfs none /mnt'").status == 0;
}

// Runs `script` (sh) with `dir` mounted as a tmpfs of `kb` KiB in a private mount namespace,
// then lists what `dir` holds (the listing follows the line "LISTING").
inline Outcome OnSmallDisk(const std::string& dir, int kb, const std::string& script) {
  std::filesystem::create_directories(dir);
  return RunCommand("unshare -rm sh -c 'mount -t tmpfs -o size=" + std::to_string(kb) + "k none " +
                    dir + " && " + script + "; rc=$?; echo LISTING; ls -A " + dir + "; exit $rc'");
}

// Exit codes of the apps (docs/apps.md, "Exit codes").
constexpr int kExitRegression = 1, kExitBadInput = 2, kExitIoFault = 3, kExitBusy = 4;

}  // namespace hrc_test

#endif  // HRC_TESTS_APP_RUNNER_H_
