#include "hrc/eval/frontier.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace hrc {
namespace {

FrontierRow Row(const std::string& policy, double cycle_min, double halts, double success = 1) {
  FrontierRow r;
  r.label = policy;
  r.spec.policy = policy;
  r.result.Metric(kCycleTimeMetric).mean = cycle_min;
  r.result.Metric(kHaltsMetric).mean = halts;
  r.result.Metric(kSuccessMetric).mean = success;
  return r;
}

TEST(FrontierTest, ParsesPolicyNameAndSettings) {
  const Config base = hrc_test::MakeConfig();
  FrontierSpec s = ParseFrontierSpec("rollout@reward.lambda=0.005@planner.copies=8", base);
  EXPECT_EQ(s.policy, "rollout");
  EXPECT_EQ(s.name, "");
  ASSERT_EQ(s.settings.size(), 2u);
  EXPECT_EQ(s.SettingLabel(), "lambda=0.005 copies=8");
  EXPECT_EQ(ApplySpec(base, s).reward.lambda, 0.005);
  EXPECT_EQ(ApplySpec(base, s).planner.copies, 8);
  s = ParseFrontierSpec("long|clairvoyant@planner.horizon_s=3600", base);
  EXPECT_EQ(s.name, "long");
  EXPECT_EQ(s.policy, "clairvoyant");
  EXPECT_EQ(ParseFrontierSpec("greedy", base).settings.size(), 0u);
}

TEST(FrontierTest, BadSpecsNameTheProblem) {
  const Config base = hrc_test::MakeConfig();
  auto message = [&](const std::string& text) {
    try {
      ParseFrontierSpec(text, base);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message("rollout@planner.copies=0"),
            "--point: key 'planner.copies' expects an integer in [1, 256], got '0' (forks per "
            "action; at most 256)");
  EXPECT_NE(message("rollout@lambda").find("setting 'lambda' is not key=value"), std::string::npos);
  EXPECT_NE(message("").find("expected [NAME|]POLICY"), std::string::npos);
  EXPECT_NE(message("|greedy").find("empty name"), std::string::npos);
  EXPECT_NE(message("rollout@no.such=1").find("no.such"), std::string::npos);
}

TEST(FrontierTest, MarksTheFrontAndTheBoundAtEqualOrFewerHalts) {
  std::vector<FrontierRow> rows = {
      Row("greedy", 25.0, 16.0),      // front: fastest
      Row("rule", 33.0, 5.0),         // dominated by the planner at 27 / 1
      Row("planner", 27.0, 1.0),      // front
      Row("planner", 28.0, 0.0),      // front: no halts
      Row("clairvoyant", 25.5, 2.0),  // front
      Row("clairvoyant", 29.0, 0.0),  // dominated by the planner at 28 / 0
      Row("stuck", 20.0, 0.0, 0.9),   // fastest but leaves orders unfinished: not on the front
  };
  MarkFrontier("clairvoyant", &rows);
  EXPECT_TRUE(rows[0].front);
  EXPECT_FALSE(rows[1].front);
  EXPECT_TRUE(rows[2].front);
  EXPECT_TRUE(rows[3].front);
  EXPECT_TRUE(rows[4].front);
  EXPECT_FALSE(rows[5].front);
  EXPECT_FALSE(rows[6].front);
  EXPECT_TRUE(rows[4].bound && rows[5].bound && !rows[0].bound);
  // the bound's best cycle time with at most the row's halts (and at least its success)
  EXPECT_DOUBLE_EQ(*rows[0].bound_min, 25.5);  // 16 halts: both bound points qualify
  EXPECT_DOUBLE_EQ(*rows[1].bound_min, 25.5);
  EXPECT_DOUBLE_EQ(*rows[2].bound_min, 29.0);  // 1 halt: only the 0-halt bound point
  EXPECT_DOUBLE_EQ(*rows[3].bound_min, 29.0);
  EXPECT_DOUBLE_EQ(*rows[6].bound_min, 29.0);
  const std::string table = FrontierMarkdown(rows);
  EXPECT_NE(table.find("| rule | - | 33.00 ± 0.00 | 5.00 ± 0.00 | 100% |  | 25.50 | +7.50 min "
                       "(+29.4%) |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| planner | - | 28.00 ± 0.00 | 0.00 ± 0.00 | 100% | front | 29.00 | "
                       "-1.00 min (-3.4%) |"),
            std::string::npos)
      << table;
  // no bound point halts as little: said so
  rows = {Row("planner", 28.0, 0.0), Row("clairvoyant", 25.0, 2.0)};
  MarkFrontier("clairvoyant", &rows);
  EXPECT_FALSE(rows[0].bound_min.has_value());
  EXPECT_NE(FrontierMarkdown(rows).find("none: the bound halts more"), std::string::npos);
  EXPECT_NE(FrontierCsv(rows).find("planner,,,0,28,0,0,0,1,1,0,,\n"), std::string::npos)
      << FrontierCsv(rows);
}

TEST(FrontierTest, CsvReadsBackForRedrawing) {
  std::vector<FrontierRow> rows = {Row("greedy", 25.5, 17.0), Row("clairvoyant", 26.3, 0.0)};
  rows[1].spec.settings = {{"reward.lambda", "0.005"}};
  rows[0].result.episodes.resize(50);
  rows[1].result.episodes.resize(50);
  rows[0].result.physics = rows[1].result.physics = "dynamic";
  MarkFrontier("clairvoyant", &rows);
  std::vector<FrontierRow> back = ReadFrontierCsv(FrontierCsv(rows), "f.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].label, "clairvoyant");
  EXPECT_EQ(back[1].spec.SettingLabel(), "lambda=0.005");
  EXPECT_EQ(back[0].result.episodes.size(), 50u);
  EXPECT_EQ(back[0].result.physics, "dynamic");
  EXPECT_DOUBLE_EQ(back[0].result.Value(kCycleTimeMetric), 25.5);
  EXPECT_EQ(FrontierCsv(back), FrontierCsv(rows));
  EXPECT_EQ(back[0].front, rows[0].front);
  EXPECT_TRUE(back[1].bound);
  EXPECT_EQ(FrontierMarkdown(back), FrontierMarkdown(rows));
  try {
    ReadFrontierCsv("header\ngreedy,,dynamic,50,x,1,2,3,1,0,0,,\n", "f.csv");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "f.csv:2: a number column does not hold a number");
  }
  EXPECT_THROW(ReadFrontierCsv("header\ngreedy,1,2\n", "f.csv"), ConfigError);
  EXPECT_THROW(ReadFrontierCsv("header\n", "f.csv"), ConfigError);
}

}  // namespace
}  // namespace hrc
