#include "hrc/eval.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace hrc {
namespace {

TEST(EvalTest, SummaryMatchesHandComputation) {
  Summary s = Summarize(std::vector<double>{1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, 1.2909944487, 1e-9);
  EXPECT_NEAR(s.ci95, 3.182 * 1.2909944487 / 2, 1e-9);
  Summary one = Summarize(std::vector<double>{5});
  EXPECT_EQ(one.mean, 5);
  EXPECT_EQ(one.ci95, 0);
}

TEST(EvalTest, ResultsIdenticalAcrossThreadCounts) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=8"});
  auto make = [] { return MakePolicy("greedy"); };
  EvalResult one = Evaluate(c, "greedy", make, 4, 11, 1);
  EvalResult two = Evaluate(c, "greedy", make, 4, 11, 2);
  EvalResult four = Evaluate(c, "greedy", make, 4, 11, 4);
  ASSERT_EQ(one.episodes.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    for (const EvalResult* r : {&two, &four}) {
      EXPECT_EQ(one.episodes[i].sim_s, r->episodes[i].sim_s);
      EXPECT_EQ(one.episodes[i].halts, r->episodes[i].halts);
      EXPECT_EQ(one.episodes[i].episode_return, r->episodes[i].episode_return);
      EXPECT_EQ(one.episodes[i].min_separation_m, r->episodes[i].min_separation_m);
    }
  }
  EXPECT_EQ(ToCsv(one), ToCsv(four));
}

TEST(EvalTest, JsonHasTheDocumentedKeys) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=3"});
  EvalResult r = Evaluate(
      c, "random", [] { return MakePolicy("random"); }, 2, 0, 2);
  std::string json = ToJson(r);
  for (const char* key : {"\"policy\": \"random\"", "\"episodes\": 2", "\"obs_dim\": 63",
                          "\"n_actions\": 9", "\"physics\": \"kinematic\"", "\"cycle_time_min\"",
                          "\"halts\"", "\"halted_s\"", "\"slowed_s\"", "\"min_separation_m\"",
                          "\"waits\"", "\"tool_changes\"", "\"success_rate\"", "\"ci95\""}) {
    EXPECT_NE(json.find(key), std::string::npos) << key;
  }
  std::string table = MarkdownTable({r});
  EXPECT_NE(table.find("| random | kinematic | 2 |"), std::string::npos) << table;
}

}  // namespace
}  // namespace hrc
