// Parameter sweeps: grid parsing, Pareto fronts, CSV, thread-count invariance.
#include "hrc/eval/sweep.h"

#include <gtest/gtest.h>

#include "hrc/learner/registry.h"
#include "test_util.h"

namespace hrc {
namespace {

class SweepTest : public hrc_test::MujocoTest {};

std::string ErrorOf(const std::string& spec) {
  try {
    ParseSweepAxis(spec, Config{});
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST_F(SweepTest, ParsesInclusiveRangesWithoutDrift) {
  SweepAxis a = ParseSweepAxis("ssm.v_human=0.1:0.3:0.1", Config{});
  EXPECT_EQ(a.key, "ssm.v_human");
  EXPECT_EQ(a.values, (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(ParseSweepAxis("ssm.t_stop=0.25:0.25:1", Config{}).values.size(), 1u);
  EXPECT_EQ(ParseSweepAxis("ssm.slow_margin=0.05:0.95:0.1", Config{}).values.size(), 10u);
}

TEST_F(SweepTest, BadSpecsAreNamed) {
  EXPECT_EQ(ErrorOf("ssm.v_human"),
            "--sweep 'ssm.v_human': expected key=start:stop:step, e.g. ssm.v_human=1.0:2.0:0.25");
  EXPECT_EQ(ErrorOf("ssm.v_human=1:2"),
            "--sweep 'ssm.v_human=1:2': expected key=start:stop:step with three numbers");
  EXPECT_EQ(ErrorOf("ssm.v_human=2:1:0.1"),
            "--sweep 'ssm.v_human=2:1:0.1': needs step > 0 and start <= stop");
  EXPECT_EQ(ErrorOf("ssm.v_human=1:2:0"),
            "--sweep 'ssm.v_human=1:2:0': needs step > 0 and start <= stop");
  EXPECT_EQ(ErrorOf("ssm.v_hman=1:2:0.5"), "--sweep: unknown key 'ssm.v_hman'");
  EXPECT_NE(ErrorOf("ssm.slow_margin=0:1:0.5")
                .find("key 'ssm.slow_margin' expects a number in [0.01, 3], got '0'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("ssm.model=1:2:1").find("key 'ssm.model' expects iso15066 | zones"),
            std::string::npos);
  EXPECT_NE(ErrorOf("ssm.v_human=0:100000:1").find("at most 1000"), std::string::npos);
}

TEST_F(SweepTest, GridIsFirstAxisSlowest) {
  std::vector<SweepAxis> axes = {{"ssm.v_human", {1, 2}}, {"ssm.t_stop", {0.2, 0.3, 0.4}}};
  std::vector<SweepPoint> grid = SweepGrid(axes);
  ASSERT_EQ(grid.size(), 6u);
  EXPECT_EQ(grid[0].Label(), "v_human=1 t_stop=0.2");
  EXPECT_EQ(grid[2].Label(), "v_human=1 t_stop=0.4");
  EXPECT_EQ(grid[3].Label(), "v_human=2 t_stop=0.2");
  Config c = ApplyPoint(Config{}, grid[5]);
  EXPECT_EQ(c.ssm.v_human, 2);
  EXPECT_EQ(c.ssm.t_stop, 0.4);
}

SweepRow Row(const std::string& policy, double cycle, double halts, double success = 1) {
  SweepRow r;
  r.policy = policy;
  r.result.Metric(kCycleTimeMetric).mean = cycle;
  r.result.Metric(kHaltsMetric).mean = halts;
  r.result.Metric(kSuccessMetric).mean = success;
  return r;
}

TEST_F(SweepTest, ParetoFrontPerPolicyAmongBestSuccess) {
  std::vector<SweepRow> rows = {
      Row("a", 25, 20),      // front: fastest
      Row("a", 26, 15),      // front
      Row("a", 27, 16),      // dominated by (26, 15)
      Row("a", 26, 15),      // ties are not dominated
      Row("a", 60, 3, 0.5),  // fewest halts, but leaves orders unfinished
      Row("b", 30, 30),      // the only row of b: its front, though a dominates it
  };
  MarkParetoFronts(&rows);
  std::vector<bool> front;
  for (const SweepRow& r : rows) front.push_back(r.pareto);
  EXPECT_EQ(front, (std::vector<bool>{true, true, false, true, false, true}));
}

TEST_F(SweepTest, ResultsDoNotDependOnThreadsAndMatchEvaluate) {
  Config base = hrc_test::MakeConfig();
  std::vector<SweepPolicy> policies = {
      {"greedy", ResolvePolicy("greedy", hrc_test::MakeConfig())},
      {"proactive-rule", ResolvePolicy("proactive-rule", hrc_test::MakeConfig())}};
  std::vector<SweepAxis> axes = {{"ssm.v_human", {1.0, 2.0}}};
  auto grid = SweepGrid(axes);
  std::vector<SweepRow> one = RunSweep(base, policies, grid, 3, 50, 1);
  std::vector<SweepRow> two = RunSweep(base, policies, grid, 3, 50, 2);
  ASSERT_EQ(one.size(), 4u);
  for (size_t i = 0; i < one.size(); ++i) {
    for (int e = 0; e < 3; ++e) {
      EXPECT_EQ(one[i].result.episodes[e].sim_s, two[i].result.episodes[e].sim_s);
      EXPECT_EQ(one[i].result.episodes[e].halts, two[i].result.episodes[e].halts);
    }
  }
  // a sweep point is the same evaluation as hrc_eval with that setting
  EvalResult direct = Evaluate(ApplyPoint(base, grid[1]), "proactive-rule",
                               ResolvePolicy("proactive-rule", hrc_test::MakeConfig()), 3, 50, 2);
  EXPECT_EQ(one[3].policy, "proactive-rule");
  EXPECT_EQ(one[3].result.Value(kCycleTimeMetric), direct.Value(kCycleTimeMetric));
  EXPECT_EQ(one[3].result.Value(kHaltsMetric), direct.Value(kHaltsMetric));

  std::string csv = SweepCsv(one, axes);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "policy,physics,ssm.v_human,episodes,cycle_time_min_mean,cycle_time_min_std,"
            "cycle_time_min_ci95,halts_mean,halts_std,halts_ci95,halted_s_mean,halted_s_std,"
            "halted_s_ci95,slowed_s_mean,slowed_s_std,slowed_s_ci95,min_separation_m_mean,"
            "min_separation_m_std,min_separation_m_ci95,waits_mean,waits_std,waits_ci95,"
            "tool_changes_mean,tool_changes_std,tool_changes_ci95,success_rate,physics_faults,"
            "pareto");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(csv.find("greedy,kinematic,1,3,"), csv.find('\n') + 1);
}

}  // namespace
}  // namespace hrc
