// The episode metrics: one table that is the single source of every metric's name, unit,
// aggregation over episodes and the outputs that show it (docs/DESIGN.md#metrics).
#ifndef HRC_EVAL_METRICS_H_
#define HRC_EVAL_METRICS_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/env/env.h"

namespace hrc {

// Mean, sample standard deviation and 95% confidence half-width (Student t) of a sample, and
// its total.
struct Summary {
  double mean = 0, std = 0, ci95 = 0;
  size_t n = 0;    // values summarized
  double sum = 0;  // their total
};

// Returns the summary of `values`: mean, sample std and 95% CI t * std / sqrt(n) (two-sided
// Student t with n - 1 degrees of freedom, tabulated to 30, then 1.96 + 2.4 / dof) and total.
Summary Summarize(const std::vector<double>& values);

// How a metric's per-episode values aggregate over a set of episodes.
enum class Aggregate {
  kMean,  // mean with its std and 95% CI, over the episodes that define the metric
  kRate,  // the share of episodes where the value is 1 (a yes/no outcome)
  kSum,   // the total over the episodes
};

// The outputs a metric shows in (bits of EpisodeMetric::views).
enum MetricView : unsigned {
  kEpisodeCsvView = 1u << 0,  // a column of the per-episode CSV (hrc_eval --csv)
  kJsonView = 1u << 1,        // an entry of "metrics" in the JSON (hrc_eval --json, eval.*.json)
  kEvalTableView = 1u << 2,   // a column of the evaluation's Markdown table (hrc_eval, eval.md)
  kSweepCsvView = 1u << 3,    // columns of the sweep CSV (hrc_sweep --csv)
  // the headline metrics: the columns of the sweep's and the frontier's tables, the frontier's
  // CSV and the regression baseline's keys
  kHeadlineView = 1u << 4,
};

// One entry of the metric table: a quantity measured per episode (`value` of its statistics)
// and how the evaluation reports it.
struct EpisodeMetric {
  const char* key;             // the aggregate's name: JSON, sweep and frontier CSV, baselines
  const char* episode_column;  // its per-episode column (the per-episode CSV)
  const char* header;          // the title of its Markdown column
  const char* unit;
  Aggregate aggregate;
  int digits;      // decimals in Markdown tables (a rate: of its percentage)
  bool ci;         // Markdown tables show the mean ± the 95% CI (else the mean alone)
  bool count;      // an integer per episode (and so its sum), written as one
  unsigned views;  // MetricView bits
  const char* doc;
  double (*value)(const EpisodeStats& e);
  // whether episode `e` defines the metric (null: every episode does); the aggregate is over
  // the episodes that do, and tables show "-" when none does
  bool (*defined)(const EpisodeStats& e) = nullptr;

  // Returns whether the metric shows in `view`.
  bool In(MetricView view) const { return (views & view) != 0; }
};

// The keys of the metrics the evaluation code reasons about (the Pareto fronts: cycle time
// against halts among the best success rate; the physics-fault warning).
inline constexpr char kCycleTimeMetric[] = "cycle_time_min";
inline constexpr char kHaltsMetric[] = "halts";
inline constexpr char kSuccessMetric[] = "success_rate";
inline constexpr char kPhysicsFaultsMetric[] = "physics_faults";

// Returns the metric table, in the column order of every output.
const std::vector<EpisodeMetric>& MetricTable();

// Returns the index of metric `key` in the table (-1 if it has none).
int MetricIndex(std::string_view key);

// Returns the metric `key`. Throws std::out_of_range naming an unknown key.
const EpisodeMetric& MetricByKey(std::string_view key);

// Returns the metrics that show in `view`, in table order.
std::vector<const EpisodeMetric*> MetricsIn(MetricView view);

// Returns the summary of `metric` over the episodes of `episodes` that define it.
Summary SummarizeMetric(const EpisodeMetric& metric, const std::vector<EpisodeStats>& episodes);

// Returns the single number `summary` reports for `metric`: its mean (a rate: the share) or,
// for a sum, the total.
double MetricValue(const EpisodeMetric& metric, const Summary& summary);

// Sets the single number of `metric` in `summary` (the inverse of MetricValue).
void SetMetricValue(const EpisodeMetric& metric, double value, Summary* summary);

// Formats `summary` as a Markdown cell of `metric`, e.g. "25.74 ± 1.20", "0.81", "100%" or "-".
std::string MetricCell(const EpisodeMetric& metric, const Summary& summary);

// Returns the two header lines of a Markdown table: the `leading` columns, a column per metric
// of `columns` (its header), then the `trailing` columns.
std::string MetricTableHeader(const std::vector<std::string>& leading,
                              const std::vector<const EpisodeMetric*>& columns,
                              const std::vector<std::string>& trailing);

}  // namespace hrc

#endif  // HRC_EVAL_METRICS_H_
