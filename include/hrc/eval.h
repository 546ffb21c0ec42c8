// Seeded, parallel evaluation of policies and its summary statistics
// (docs/DESIGN.md#evaluation-metrics).
#ifndef HRC_EVAL_H_
#define HRC_EVAL_H_

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hrc/config.h"
#include "hrc/env.h"
#include "hrc/file_io.h"
#include "hrc/policy.h"

namespace hrc {

// Mean, sample standard deviation and 95% confidence half-width (Student t) of a sample.
struct Summary {
  double mean = 0, std = 0, ci95 = 0;
  size_t n = 0;  // values summarized
};

Summary Summarize(const std::vector<double>& values);

// The evaluation metrics (docs/DESIGN.md#evaluation-metrics) over a set of episodes.
struct EvalResult {
  std::string policy;
  std::string physics;
  std::string perception = "oracle";  // the observation layout the policy acted on
  int obs_dim = 0;                    // its size
  uint64_t seed = 0;
  std::vector<EpisodeStats> episodes;  // in seed order
  Summary cycle_time_min, halts, halted_s, slowed_s, min_separation_m, waits, tool_changes,
      episode_return, opposite_side_share;
  double success_rate = 0;
  std::array<IntentBin, kIntentBins> intent{};  // goal inference over all episodes (tracked)
  int physics_faults = 0;
  double wall_s = 0;  // running the episodes (model loading excluded)
};

// Runs one episode of `policy` on `env` from `seed` to its end and returns its statistics.
EpisodeStats RunEpisode(Env* env, Policy* policy, uint64_t seed);

// Runs `episodes` episodes with seeds seed, seed+1, ... on `threads` threads (0: all cores).
// Each worker owns its Env and policy; results do not depend on the thread count.
EvalResult Evaluate(const Config& config, const std::string& policy_name,
                    const PolicyFactory& make_policy, int episodes, uint64_t seed, int threads);

// Fills the summaries of `result` from its episodes.
void Summarize(EvalResult* result);

// Formats results as a Markdown table (one row per result). With `labels` (one per result),
// a first column headed `label_header` holds them (e.g. the operator profile).
std::string MarkdownTable(const std::vector<EvalResult>& results,
                          const std::string& label_header = "",
                          const std::vector<std::string>& labels = {});

// Formats the goal-inference accuracy of a tracked-mode result as a Markdown table: one row per
// bin of seconds before the human reaches its target (and one while it works there), with the
// ticks counted, the top-1 accuracy and the mean posterior of the true zone.
std::string IntentAccuracyMarkdown(const EvalResult& result);

// Returns the label of intent bin `bin` ("0.0-0.5 s", ..., "4.5+ s", "working").
std::string IntentBinLabel(int bin);

// Formats one result as JSON (schema in README) and as CSV (one row per episode).
std::string ToJson(const EvalResult& result);
std::string ToCsv(const EvalResult& result);

// Formats `v` with `digits` decimals (printf %.*f), e.g. for tables.
std::string FormatFixed(double v, int digits);

// Formats `v` with at most `digits` significant digits (printf %.*g), e.g. for CSV and YAML.
std::string FormatSignificant(double v, int digits);

// Returns the number of hardware threads (at least 1).
int HardwareThreads();

}  // namespace hrc

#endif  // HRC_EVAL_H_
