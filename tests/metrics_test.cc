// The metric table: its entries, the outputs it drives, and its aggregation.
#include "hrc/eval/metrics.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/eval/eval.h"
#include "hrc/eval/frontier.h"
#include "hrc/eval/sweep.h"

namespace hrc {
namespace {

std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

TEST(MetricsTest, EveryMetricHasAUniqueKeyAUnitAndADoc) {
  std::set<std::string> keys, columns, headers;
  for (const EpisodeMetric& m : MetricTable()) {
    SCOPED_TRACE(m.key);
    EXPECT_TRUE(keys.insert(m.key).second) << "duplicate key";
    EXPECT_TRUE(columns.insert(m.episode_column).second) << "duplicate per-episode column";
    EXPECT_TRUE(headers.insert(m.header).second) << "duplicate header";
    EXPECT_NE(std::string(m.unit), "");
    EXPECT_NE(std::string(m.doc), "");
    EXPECT_NE(std::string(m.header), "");
    EXPECT_NE(m.value, nullptr);
    EXPECT_NE(m.views, 0u) << "shows nowhere";
    EXPECT_GE(m.digits, 0);
    // keys and columns are CSV, JSON and YAML names
    for (char c : std::string(m.key) + m.episode_column) {
      EXPECT_TRUE(std::islower(static_cast<unsigned char>(c)) ||
                  std::isdigit(static_cast<unsigned char>(c)) || c == '_')
          << c;
    }
    EXPECT_EQ(MetricIndex(m.key), &m - MetricTable().data());
    EXPECT_EQ(&MetricByKey(m.key), &m);
  }
  EXPECT_EQ(MetricIndex("no_such_metric"), -1);
  EXPECT_THROW(MetricByKey("no_such_metric"), std::out_of_range);
  EXPECT_THROW(EvalResult().Metric("no_such_metric"), std::out_of_range);
  // the metrics the Pareto fronts and the regression baseline reason about
  EXPECT_EQ(MetricByKey(kCycleTimeMetric).aggregate, Aggregate::kMean);
  EXPECT_EQ(MetricByKey(kHaltsMetric).aggregate, Aggregate::kMean);
  EXPECT_EQ(MetricByKey(kSuccessMetric).aggregate, Aggregate::kRate);
  EXPECT_EQ(MetricByKey(kPhysicsFaultsMetric).aggregate, Aggregate::kSum);
  std::vector<std::string> headline;
  for (const EpisodeMetric* m : MetricsIn(kHeadlineView)) headline.push_back(m->key);
  EXPECT_EQ(headline, (std::vector<std::string>{kCycleTimeMetric, kHaltsMetric, kSuccessMetric}));
}

TEST(MetricsTest, EvalColumnsComeFromTheTableInItsOrder) {
  EvalResult r;
  r.policy = "p";
  r.physics = "kinematic";
  std::string csv = "policy,physics,seed", header = "| policy | physics | episodes |",
              rule = "|---|---|---|", sweep = "policy,physics,episodes";
  std::vector<std::string> json_keys;
  for (const EpisodeMetric& m : MetricTable()) {
    if (m.In(kEpisodeCsvView)) csv += std::string(",") + m.episode_column;
    if (m.In(kEvalTableView)) header += std::string(" ") + m.header + " |", rule += "---|";
    if (m.In(kJsonView)) json_keys.push_back(m.key);
    if (m.In(kSweepCsvView) && m.aggregate == Aggregate::kMean) {
      for (const char* suffix : {"_mean", "_std", "_ci95"})
        sweep += std::string(",") + m.key + suffix;
    } else if (m.In(kSweepCsvView)) {
      sweep += std::string(",") + m.key;
    }
  }
  EXPECT_EQ(FirstLine(ToCsv(r)), csv);
  const std::string table = MarkdownTable({r});
  EXPECT_EQ(FirstLine(table), header);
  EXPECT_EQ(FirstLine(table.substr(table.find('\n') + 1)), rule);
  const nlohmann::ordered_json json = nlohmann::ordered_json::parse(ToJson(r));
  std::vector<std::string> written;
  for (const auto& item : json["metrics"].items()) written.push_back(item.key());
  EXPECT_EQ(written, json_keys);
  EXPECT_EQ(FirstLine(SweepCsv({}, {})), sweep + ",pareto");

  // the formats as published (docs/, docs/runs, renders): a change to the table that moves a
  // column shows here
  EXPECT_EQ(csv,
            "policy,physics,seed,cycle_time_min,halts,halted_s,slowed_s,min_separation_m,waits,"
            "wait_s,tool_changes,redundant_tool_changes,decisions,opposite_side_actions,"
            "bench_actions,productive_actions,episode_return,success,physics_fault");
  EXPECT_EQ(header,
            "| policy | physics | episodes | cycle time (min) | halts / episode | halted (s) | "
            "slowed (s) | min separation (m) | waits | tool changes | opposite side | success |");
  EXPECT_EQ(json_keys,
            (std::vector<std::string>{"cycle_time_min", "halts", "halted_s", "slowed_s",
                                      "min_separation_m", "waits", "tool_changes", "episode_return",
                                      "opposite_side_share", "success_rate", "physics_faults"}));
  EXPECT_EQ(FirstLine(FrontierCsv({})),
            "policy,setting,physics,episodes,cycle_time_min_mean,cycle_time_min_ci95,halts_mean,"
            "halts_ci95,success_rate,front,bound,bound_min,gap_min");
}

// four episodes built by hand
std::vector<EpisodeStats> HandBuiltEpisodes() {
  std::vector<EpisodeStats> episodes(4);
  const double minutes[] = {1, 2, 3, 4};
  const int halts[] = {2, 4, 4, 6};
  const bool success[] = {true, true, false, true};
  const bool fault[] = {false, true, false, true};
  const int bench[] = {4, 0, 4, 0}, opposite[] = {1, 0, 3, 0};
  for (int i = 0; i < 4; ++i) {
    EpisodeStats& e = episodes[i];
    e.sim_s = 60 * minutes[i];
    e.halts = halts[i];
    e.success = success[i];
    e.physics_fault = fault[i];
    e.bench_actions = bench[i];
    e.opposite_side_actions = opposite[i];
  }
  return episodes;
}

TEST(MetricsTest, HandBuiltEpisodesAggregateToHandComputedValues) {
  EvalResult r;
  r.policy = "hand";
  r.physics = "kinematic";
  r.episodes = HandBuiltEpisodes();
  Summarize(&r);
  ASSERT_EQ(r.metrics.size(), MetricTable().size());

  // a mean: 1, 2, 3, 4 min: mean 2.5, std sqrt(5/3), CI t(3) std / sqrt(4)
  const Summary& cycle = r.Metric(kCycleTimeMetric);
  const double sd = std::sqrt(5.0 / 3.0);
  EXPECT_DOUBLE_EQ(cycle.mean, 2.5);
  EXPECT_NEAR(cycle.std, sd, 1e-12);
  EXPECT_NEAR(cycle.ci95, 3.182 * sd / 2, 1e-12);
  EXPECT_EQ(cycle.n, 4u);
  EXPECT_DOUBLE_EQ(cycle.sum, 10);
  // halts 2, 4, 4, 6: mean 4, std sqrt(8/3)
  EXPECT_DOUBLE_EQ(r.Value(kHaltsMetric), 4);
  EXPECT_NEAR(r.Metric(kHaltsMetric).ci95, 3.182 * std::sqrt(8.0 / 3.0) / 2, 1e-12);
  // a rate: 3 of 4 orders completed
  EXPECT_DOUBLE_EQ(r.Value(kSuccessMetric), 0.75);
  // a sum: 2 physics faults
  EXPECT_DOUBLE_EQ(r.Value(kPhysicsFaultsMetric), 2);
  // a mean over the defining episodes only: 1/4 and 3/4 of the bench actions
  const Summary& share = r.Metric("opposite_side_share");
  EXPECT_EQ(share.n, 2u);
  EXPECT_DOUBLE_EQ(share.mean, 0.5);
  EXPECT_NEAR(share.ci95, 12.706 * std::sqrt(0.125) / std::sqrt(2.0), 1e-12);
  // the same through SummarizeMetric
  EXPECT_EQ(SummarizeMetric(MetricByKey("opposite_side_share"), r.episodes).mean, share.mean);

  // the outputs show them as the table says
  const std::string row = MarkdownTable({r}).substr(MarkdownTable({r}).rfind("| hand"));
  EXPECT_EQ(row.substr(0, row.find(" | 0.0 ± 0.0")),
            "| hand | kinematic | 4 | 2.50 ± 2.05 | 4.00 ± 2.60");
  EXPECT_NE(row.find("| 0.50 | 75% |\n"), std::string::npos) << row;
  nlohmann::json j = nlohmann::json::parse(ToJson(r))["metrics"];
  EXPECT_DOUBLE_EQ(j["cycle_time_min"]["mean"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(j["success_rate"].get<double>(), 0.75);
  EXPECT_TRUE(j["physics_faults"].is_number_integer());
  EXPECT_EQ(j["physics_faults"].get<int>(), 2);
  const std::string csv = ToCsv(r);
  EXPECT_NE(csv.find("\nhand,kinematic,1,2,4,0,0,0,0,0,0,0,0,0,0,0,0,1,1\n"), std::string::npos)
      << csv;

  // no episode with bench actions: the share is undefined, "-" in tables
  for (EpisodeStats& e : r.episodes) e.bench_actions = 0;
  Summarize(&r);
  EXPECT_EQ(r.Metric("opposite_side_share").n, 0u);
  EXPECT_NE(MarkdownTable({r}).find("| - | 75% |"), std::string::npos);
}

TEST(MetricsTest, CellsAndSingleNumbersFollowTheAggregate) {
  Summary s;
  s.mean = 0.5;
  s.ci95 = 0.126;
  s.sum = 3;
  s.n = 2;
  EXPECT_EQ(MetricCell(MetricByKey(kCycleTimeMetric), s), "0.50 ± 0.13");
  EXPECT_EQ(MetricCell(MetricByKey("min_separation_m"), s), "0.500 ± 0.126");
  EXPECT_EQ(MetricCell(MetricByKey(kSuccessMetric), s), "50%");
  EXPECT_EQ(MetricCell(MetricByKey("opposite_side_share"), s), "0.50");
  EXPECT_EQ(MetricCell(MetricByKey(kPhysicsFaultsMetric), s), "3");
  EXPECT_EQ(MetricValue(MetricByKey(kSuccessMetric), s), 0.5);
  EXPECT_EQ(MetricValue(MetricByKey(kPhysicsFaultsMetric), s), 3);
  Summary t;
  SetMetricValue(MetricByKey(kPhysicsFaultsMetric), 7, &t);
  SetMetricValue(MetricByKey(kSuccessMetric), 0.25, &t);
  EXPECT_EQ(t.sum, 7);
  EXPECT_EQ(t.mean, 0.25);
}

}  // namespace
}  // namespace hrc
