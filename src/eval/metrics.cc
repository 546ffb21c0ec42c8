#include "hrc/eval/metrics.h"

#include <cmath>
#include <stdexcept>

#include "hrc/eval/eval.h"

namespace hrc {
namespace {

// two-sided 95% Student t quantiles for 1..30 degrees of freedom
double TQuantile(int dof) {
  static const double t[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                               2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                               2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                               2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return 0;
  return dof <= 30 ? t[dof - 1] : 1.96 + 2.4 / dof;
}

// where the evaluation's own outputs show a metric
constexpr unsigned kEvalViews = kEpisodeCsvView | kJsonView | kEvalTableView | kSweepCsvView;

}  // namespace

Summary Summarize(const std::vector<double>& v) {
  Summary s;
  const size_t n = v.size();
  s.n = n;
  if (n == 0) return s;
  for (double x : v) s.mean += x;
  s.sum = s.mean;
  s.mean /= n;
  if (n > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / (n - 1));
    s.ci95 = TQuantile(static_cast<int>(n) - 1) * s.std / std::sqrt(double(n));
  }
  return s;
}

// (built on first use: other translation units may ask during their static initialization)
const std::vector<EpisodeMetric>& MetricTable() {
  static const std::vector<EpisodeMetric> table = {
      {.key = kCycleTimeMetric,
       .episode_column = "cycle_time_min",
       .header = "cycle time (min)",
       .unit = "min",
       .aggregate = Aggregate::kMean,
       .digits = 2,
       .ci = true,
       .count = false,
       .views = kEvalViews | kHeadlineView,
       .doc = "simulated time at the episode's end / 60; an unfinished order counts the time "
              "limit",
       .value = [](const EpisodeStats& e) { return e.sim_s / 60; }},
      {.key = kHaltsMetric,
       .episode_column = "halts",
       .header = "halts / episode",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 2,
       .ci = true,
       .count = true,
       .views = kEvalViews | kHeadlineView,
       .doc = "mid-motion protective stops (SSM)",
       .value = [](const EpisodeStats& e) { return double(e.halts); }},
      {.key = "halted_s",
       .episode_column = "halted_s",
       .header = "halted (s)",
       .unit = "s",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = false,
       .views = kEvalViews,
       .doc = "seconds with speed override 0 while an action is in progress",
       .value = [](const EpisodeStats& e) { return e.halted_s; }},
      {.key = "slowed_s",
       .episode_column = "slowed_s",
       .header = "slowed (s)",
       .unit = "s",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = false,
       .views = kEvalViews,
       .doc = "seconds with speed override in (0, 1) while an action is in progress",
       .value = [](const EpisodeStats& e) { return e.slowed_s; }},
      {.key = "min_separation_m",
       .episode_column = "min_separation_m",
       .header = "min separation (m)",
       .unit = "m",
       .aggregate = Aggregate::kMean,
       .digits = 3,
       .ci = true,
       .count = false,
       .views = kEvalViews,
       .doc = "smallest SSM separation over every tick of the episode",
       .value = [](const EpisodeStats& e) { return e.min_separation_m; }},
      {.key = "waits",
       .episode_column = "waits",
       .header = "waits",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEvalViews,
       .doc = "Wait decisions",
       .value = [](const EpisodeStats& e) { return double(e.waits); }},
      {.key = "wait_s",
       .episode_column = "wait_s",
       .header = "waited (s)",
       .unit = "s",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = false,
       .views = kEpisodeCsvView,
       .doc = "seconds spent in Wait decisions",
       .value = [](const EpisodeStats& e) { return e.wait_s; }},
      {.key = "tool_changes",
       .episode_column = "tool_changes",
       .header = "tool changes",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEvalViews,
       .doc = "tool-change decisions",
       .value = [](const EpisodeStats& e) { return double(e.tool_changes); }},
      {.key = "redundant_tool_changes",
       .episode_column = "redundant_tool_changes",
       .header = "redundant tool changes",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEpisodeCsvView,
       .doc = "tool changes decided while the mounted tool still had productive work",
       .value = [](const EpisodeStats& e) { return double(e.redundant_tool_changes); }},
      {.key = "decisions",
       .episode_column = "decisions",
       .header = "decisions",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEpisodeCsvView,
       .doc = "decisions (environment steps) in the episode: its length",
       .value = [](const EpisodeStats& e) { return double(e.decisions); }},
      {.key = "opposite_side_actions",
       .episode_column = "opposite_side_actions",
       .header = "opposite-side actions",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEpisodeCsvView,
       .doc = "bench actions whose first work point lies on the other half of the bench (sign "
              "of x) from the human",
       .value = [](const EpisodeStats& e) { return double(e.opposite_side_actions); }},
      {.key = "bench_actions",
       .episode_column = "bench_actions",
       .header = "bench actions",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEpisodeCsvView,
       .doc = "productive actions started while the human works at a bench zone (a feeder or "
              "a box slot, not walking)",
       .value = [](const EpisodeStats& e) { return double(e.bench_actions); }},
      {.key = "productive_actions",
       .episode_column = "productive_actions",
       .header = "productive actions",
       .unit = "count",
       .aggregate = Aggregate::kMean,
       .digits = 1,
       .ci = true,
       .count = true,
       .views = kEpisodeCsvView,
       .doc = "productive (neither Wait nor tool-change) decisions",
       .value = [](const EpisodeStats& e) { return double(e.productive_actions); }},
      {.key = "episode_return",
       .episode_column = "episode_return",
       .header = "return",
       .unit = "reward",
       .aggregate = Aggregate::kMean,
       .digits = 2,
       .ci = true,
       .count = false,
       .views = kEpisodeCsvView | kJsonView,
       .doc = "sum of the step rewards",
       .value = [](const EpisodeStats& e) { return e.episode_return; }},
      {.key = "opposite_side_share",
       .episode_column = "opposite_side_share",
       .header = "opposite side",
       .unit = "share",
       .aggregate = Aggregate::kMean,
       .digits = 2,
       .ci = false,
       .count = false,
       .views = kJsonView | kEvalTableView,
       .doc = "Opposite Side Tasking: opposite_side_actions / bench_actions, over the episodes "
              "with bench actions",
       .value =
           [](const EpisodeStats& e) { return double(e.opposite_side_actions) / e.bench_actions; },
       .defined = [](const EpisodeStats& e) { return e.bench_actions > 0; }},
      {.key = kSuccessMetric,
       .episode_column = "success",
       .header = "success",
       .unit = "share of episodes",
       .aggregate = Aggregate::kRate,
       .digits = 0,
       .ci = false,
       .count = true,
       .views = kEvalViews | kHeadlineView,
       .doc = "the order was completed (terminated by success)",
       .value = [](const EpisodeStats& e) { return double(e.success); }},
      {.key = kPhysicsFaultsMetric,
       .episode_column = "physics_fault",
       .header = "physics faults",
       .unit = "episodes",
       .aggregate = Aggregate::kSum,
       .digits = 0,
       .ci = false,
       .count = true,
       .views = kEpisodeCsvView | kJsonView | kSweepCsvView,
       .doc = "the episode was truncated by a physics fault (dynamic mode: the solver diverged)",
       .value = [](const EpisodeStats& e) { return double(e.physics_fault); }},
  };
  return table;
}

int MetricIndex(std::string_view key) {
  const std::vector<EpisodeMetric>& table = MetricTable();
  for (size_t i = 0; i < table.size(); ++i) {
    if (key == table[i].key) return static_cast<int>(i);
  }
  return -1;
}

const EpisodeMetric& MetricByKey(std::string_view key) {
  const int i = MetricIndex(key);
  if (i < 0) throw std::out_of_range("no metric '" + std::string(key) + "' in the metric table");
  return MetricTable()[i];
}

std::vector<const EpisodeMetric*> MetricsIn(MetricView view) {
  std::vector<const EpisodeMetric*> metrics;
  for (const EpisodeMetric& m : MetricTable()) {
    if (m.In(view)) metrics.push_back(&m);
  }
  return metrics;
}

Summary SummarizeMetric(const EpisodeMetric& metric, const std::vector<EpisodeStats>& episodes) {
  std::vector<double> values;
  values.reserve(episodes.size());
  for (const EpisodeStats& e : episodes) {
    if (!metric.defined || metric.defined(e)) values.push_back(metric.value(e));
  }
  return Summarize(values);
}

double MetricValue(const EpisodeMetric& metric, const Summary& summary) {
  return metric.aggregate == Aggregate::kSum ? summary.sum : summary.mean;
}

void SetMetricValue(const EpisodeMetric& metric, double value, Summary* summary) {
  (metric.aggregate == Aggregate::kSum ? summary->sum : summary->mean) = value;
}

std::string MetricTableHeader(const std::vector<std::string>& leading,
                              const std::vector<const EpisodeMetric*>& columns,
                              const std::vector<std::string>& trailing) {
  std::string names = "|", rule = "|";
  auto add = [&](const std::string& name) {
    names += " " + name + " |";
    rule += "---|";
  };
  for (const std::string& name : leading) add(name);
  for (const EpisodeMetric* m : columns) add(m->header);
  for (const std::string& name : trailing) add(name);
  return names + "\n" + rule + "\n";
}

std::string MetricCell(const EpisodeMetric& m, const Summary& s) {
  if (m.defined && s.n == 0) return "-";
  switch (m.aggregate) {
    case Aggregate::kRate:
      return FormatFixed(100 * s.mean, m.digits) + "%";
    case Aggregate::kSum:
      return FormatFixed(s.sum, m.digits);
    case Aggregate::kMean:
      break;
  }
  if (!m.ci) return FormatFixed(s.mean, m.digits);
  return FormatFixed(s.mean, m.digits) + " ± " + FormatFixed(s.ci95, m.digits);
}

}  // namespace hrc
