// Regression baselines: file validation, tolerance math, and that a check fails when the
// behaviour moves. The RegressionSuite tests run the committed baseline (ctest label
// `regression`).
#include "hrc/eval/regression.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "hrc/env/policy.h"
#include "hrc/learner/ppo.h"
#include "hrc/learner/registry.h"
#include "test_util.h"

namespace hrc {
namespace {

std::string Temp(const std::string& name, const std::string& text) {
  std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& text) {
  std::string path = Temp("bad_baseline.yaml", text);
  try {
    LoadBaseline(path);
  } catch (const ConfigError& e) {
    std::string message = e.what();
    return message.substr(message.find(": ") + 2);  // without the file name
  }
  return "";
}

PolicyFactory Resolve(const std::string& policy) {
  return ResolvePolicy(policy, hrc_test::MakeConfig());
}

constexpr char kGood[] = R"(seed: 7
episodes: 3
tolerance:
  cycle_time_min: {abs: 0.3, rel: 0.02}
  halts: {abs: 0.5, rel: 0.1}
  success_rate: {abs: 0.1, rel: 0}
entries:
  - policy: greedy
    physics: kinematic
    cycle_time_min: 0
    halts: 0
    success_rate: 0
)";

class RegressionTest : public hrc_test::MujocoTest {};

TEST_F(RegressionTest, ToleranceIsTheLargerOfAbsoluteAndRelative) {
  Tolerance t{0.5, 0.1};
  EXPECT_DOUBLE_EQ(t.Allowed(2), 0.5);
  EXPECT_DOUBLE_EQ(t.Allowed(16), 1.6);
  EXPECT_DOUBLE_EQ(t.Allowed(-16), 1.6);
}

TEST_F(RegressionTest, LoadsAndRoundTripsAFile) {
  Baseline b = LoadBaseline(Temp("good.yaml", kGood));
  EXPECT_EQ(b.seed, 7u);
  EXPECT_EQ(b.episodes, 3);
  EXPECT_EQ(b.tolerance.at("halts").abs, 0.5);
  EXPECT_EQ(b.tolerance.at("cycle_time_min").rel, 0.02);
  EXPECT_EQ(b.tolerance.size(), MetricsIn(kHeadlineView).size());
  EXPECT_EQ(b.entries[0].expected.size(), MetricsIn(kHeadlineView).size());
  ASSERT_EQ(b.entries.size(), 1u);
  EXPECT_EQ(b.entries[0].policy, "greedy");
  Baseline again = LoadBaseline(Temp("again.yaml", BaselineYaml(b)));
  EXPECT_EQ(BaselineYaml(again), BaselineYaml(b));
  // paths are relative to the file's folder; names stay names
  BaselineEntry trained{"../runs/x", Physics::kKinematic, {}};
  b.path = "/a/b/baseline.yaml";
  EXPECT_EQ(b.ResolvePolicyPath(trained), "/a/runs/x");
  EXPECT_EQ(b.ResolvePolicyPath(b.entries[0]), "greedy");
}

TEST_F(RegressionTest, BadFilesAreNamed) {
  EXPECT_NE(ErrorOf("seed: [1\n").find("malformed YAML at line"), std::string::npos);
  std::string no_seed = std::string(kGood).substr(std::string(kGood).find('\n') + 1);
  EXPECT_EQ(ErrorOf(no_seed), "key 'seed' expects a number in [0, 1e+15], missing");
  std::string s = kGood;
  EXPECT_EQ(ErrorOf(s.replace(s.find("episodes: 3"), 11, "episodes: 0")),
            "key 'episodes' expects a number in [1, 10000]");
  s = kGood;
  EXPECT_EQ(ErrorOf(s.replace(s.find("physics: kinematic"), 18, "physics: fast")),
            "key 'entries[0].physics' expects dynamic | kinematic, got 'fast'");
  s = kGood;
  EXPECT_EQ(ErrorOf(s.replace(s.find("halts: {abs: 0.5, rel: 0.1}"), 27, "halts: 3")),
            "key 'tolerance.halts' expects {abs: A, rel: R}, missing");
  s = kGood;
  EXPECT_EQ(ErrorOf(s.replace(s.find("success_rate: 0\n"), 16, "success_rate: 2\n")),
            "key 'entries[0].success_rate' expects a number in [0, 1]");
  try {
    LoadBaseline("/nonexistent/baseline.yaml");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "/nonexistent/baseline.yaml: cannot read baseline file (No such file or "
                 "directory)");
  }
}

// bless, check again (passes), then change the SSM: the check reports the regression
TEST_F(RegressionTest, BlessedBaselinePassesAndAnSsmChangeFails) {
  Baseline b = LoadBaseline(Temp("bless.yaml", kGood));
  Config config = hrc_test::MakeConfig();
  std::vector<EntryCheck> first = CheckBaseline(b, config, Resolve, 2);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_FALSE(first[0].ok()) << "an all-zero baseline must fail";
  Baseline blessed = Bless(b, first);
  EXPECT_EQ(blessed.entries[0].expected.at("halts"), first[0].now.at("halts"));
  EXPECT_TRUE(CheckBaseline(blessed, config, Resolve, 1)[0].ok());

  Config stricter = hrc_test::MakeConfig({"ssm.v_human=2.6"});
  std::vector<EntryCheck> moved = CheckBaseline(blessed, stricter, Resolve, 2);
  EXPECT_FALSE(moved[0].ok());
  std::string report = RegressionReport(moved);
  EXPECT_NE(report.find("| greedy | kinematic | halts | "), std::string::npos) << report;
  EXPECT_NE(report.find("REGRESSION"), std::string::npos) << report;
  // only the requested mode is checked
  EXPECT_TRUE(CheckBaseline(blessed, config, Resolve, 2, "dynamic").empty());
}

// the committed baseline (both policies, both modes) holds for the code as it is
TEST(RegressionSuite, CommittedBaselineHolds) {
  Baseline b = LoadBaseline(std::string(HRC_SOURCE_DIR) + "/tests/regression/baseline.yaml");
  std::vector<EntryCheck> checks = CheckBaseline(b, hrc_test::MakeConfig(), Resolve, 0);
  std::string report = RegressionReport(checks);
  std::printf("%s", report.c_str());
  ASSERT_EQ(checks.size(), b.entries.size());
  for (const EntryCheck& c : checks) EXPECT_TRUE(c.ok()) << report;
}

// evaluated under a deliberately different SSM setting, the committed baseline's check fails
// through the app, with old vs new printed and a non-zero exit
TEST(RegressionSuite, AppReportsRegressionUnderDifferentSsm) {
  std::string cmd = std::string(HRC_BINARY_DIR) + "/hrc_eval --baseline " + HRC_SOURCE_DIR +
                    "/tests/regression/baseline.yaml --physics-only kinematic "
                    "--set ssm.v_human=2.6 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  int raw = pclose(p);
  EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, 1) << out;
  EXPECT_NE(out.find("REGRESSION"), std::string::npos) << out;
  EXPECT_NE(out.find("| greedy | kinematic | halts | 16.3 |"), std::string::npos) << out;
  EXPECT_NE(out.find("outside tolerance"), std::string::npos) << out;
  EXPECT_EQ(out.find("| dynamic |"), std::string::npos) << out;
}

}  // namespace
}  // namespace hrc
