// Seeded, parallel evaluation of policies and its summary statistics
// (docs/DESIGN.md#evaluation-metrics).
#ifndef HRC_EVAL_EVAL_H_
#define HRC_EVAL_EVAL_H_

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/env/policy.h"
#include "hrc/eval/metrics.h"

namespace hrc {

// The evaluation metrics (docs/DESIGN.md#evaluation-metrics) over a set of episodes.
struct EvalResult {
  std::string policy;
  std::string physics;
  std::string perception = "oracle";  // the observation layout the policy acted on
  int obs_dim = 0;                    // its size
  int num_actions = 0;                // the cell's actions
  std::string cell;                   // the cell's name
  uint64_t seed = 0;
  std::vector<EpisodeStats> episodes;  // in seed order
  // the aggregate of every metric of the metric table over the episodes, in table order
  std::vector<Summary> metrics = std::vector<Summary>(MetricTable().size());
  std::array<IntentBin, kIntentBins> intent{};  // goal inference over all episodes (tracked)
  std::vector<FilterCalibration> calibrations;  // the goal filter's, per episode (tracked)
  FilterCalibration calibration;                // and summed over the episodes
  double wall_s = 0;                            // running the episodes (model loading excluded)

  // Returns the aggregate of metric `key`. Throws std::out_of_range naming an unknown key.
  const Summary& Metric(std::string_view key) const;
  Summary& Metric(std::string_view key);
  // Returns the single number reported for metric `key` (MetricValue: a mean, rate or sum).
  double Value(std::string_view key) const;
};

// One operating point of a policy: its mean cycle time, mean halts and success rate.
struct OperatingPoint {
  double cycle_time_min = 0;
  double halts = 0;
  double success_rate = 0;
};

// Returns the operating point of `result` (the metrics kCycleTimeMetric, kHaltsMetric and
// kSuccessMetric).
OperatingPoint OperatingPointOf(const EvalResult& result);

// Returns, for each of `points`, whether it is on the Pareto front of (cycle time, halts), both
// minimized, among the points with the best success rate of `points` (within 1e-12: a point that
// leaves more orders unfinished is no operating point, however fast or few its halts). A
// candidate is on the front when no other candidate dominates it: at most its cycle time and
// halts, and less in one of them (so equal points are all on the front). Empty for no points.
std::vector<bool> ParetoFront(const std::vector<OperatingPoint>& points);

// Runs `episodes` episodes with seeds seed, seed+1, ... on `threads` threads (0: all cores).
// Each worker owns its Env and policy; results do not depend on the thread count.
EvalResult Evaluate(const Config& config, const std::string& policy_name,
                    const PolicyFactory& make_policy, int episodes, uint64_t seed, int threads);

// Fills the metrics (every row of the metric table), the goal-inference bins and the filter
// calibration of `result` from its episodes.
void Summarize(EvalResult* result);

// Formats results as a Markdown table (one row per result; a column per metric of the table's
// kEvalTableView). With `labels` (one per result), a first column headed `label_header` holds
// them (e.g. the operator profile).
std::string MarkdownTable(const std::vector<EvalResult>& results,
                          const std::string& label_header = "",
                          const std::vector<std::string>& labels = {});

// Formats the goal-inference accuracy of a tracked-mode result as a Markdown table: one row per
// bin of seconds before the human reaches its target (and one while it works there), with the
// ticks counted, the top-1 accuracy and the mean posterior of the true zone.
std::string IntentAccuracyMarkdown(const EvalResult& result);

// Returns the label of intent bin `bin` ("0.0-0.5 s", ..., "4.5+ s", "working").
std::string IntentBinLabel(int bin);

// Formats the goal filter's calibration of a tracked-mode result (Env::calibration)
// as three Markdown tables: the reliability of the zone posterior while the human walks (per
// bin of the stated probability: ticks × zones, mean stated probability, observed frequency of
// the zone being the target), and the expected seconds to arrival and to leaving against the
// seconds it took (per bin of the prediction: ticks, mean predicted, mean observed).
std::string CalibrationMarkdown(const EvalResult& result);

// Formats one result as JSON ("metrics" holds the metric table's kJsonView
// metrics) and as CSV (one row per episode; a column per metric of kEpisodeCsvView).
std::string ToJson(const EvalResult& result);
std::string ToCsv(const EvalResult& result);

// Formats `v` with `digits` decimals (printf %.*f), e.g. for tables.
std::string FormatFixed(double v, int digits);

// Formats `v` with at most `digits` significant digits (printf %.*g), e.g. for CSV and YAML.
std::string FormatSignificant(double v, int digits);

// Returns the number of hardware threads (at least 1).
int HardwareThreads();

}  // namespace hrc

#endif  // HRC_EVAL_EVAL_H_
