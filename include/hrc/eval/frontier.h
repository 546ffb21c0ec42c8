// The scheduling frontier: policies (each optionally with its own config settings, e.g. the
// planner's trade-off knob reward.lambda) evaluated on the same seeds, the Pareto front of cycle
// time against halts over all of them, and each one's gap to a bound policy (the clairvoyant
// planner) at equal or fewer halts.
#ifndef HRC_EVAL_FRONTIER_H_
#define HRC_EVAL_FRONTIER_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/eval/eval.h"

namespace hrc {

// One point to evaluate: a policy name (baseline, planner, checkpoint or run folder) and the
// config settings it runs under.
struct FrontierSpec {
  std::string name;  // the display name (a line in the plot); empty: the policy's label
  std::string policy;
  std::vector<std::pair<std::string, std::string>> settings;  // key, value (--set syntax)
  // Returns e.g. "lambda=0.005" (keys without their section; empty without settings).
  std::string SettingLabel() const;
};

// Parses "[NAME|]POLICY[@key=value[@key=value...]]", e.g. "rollout@reward.lambda=0.005" or
// "long|clairvoyant@planner.horizon_s=3600". Every setting is validated against the config
// schema on a copy of `base`. Throws ConfigError naming the spec and the key.
FrontierSpec ParseFrontierSpec(const std::string& text, const Config& base);

// Returns `base` with the settings of `spec` applied and validated. Throws ConfigError.
Config ApplySpec(const Config& base, const FrontierSpec& spec);

// One evaluated point of the frontier.
struct FrontierRow {
  std::string label;  // the policy's label (see PolicyLabel in the apps)
  FrontierSpec spec;
  EvalResult result;
  bool front = false;  // on the Pareto front of (cycle time, halts) over all rows
  bool bound = false;  // one of the bound policy's rows
  // the bound's best cycle time at no more halts than this row (none: every bound row halts more)
  std::optional<double> bound_min;
};

// Marks the rows on the Pareto front of (mean cycle time, mean halts), both minimized, among
// the rows with the best success rate (a point that leaves orders unfinished is no operating
// point), and for each row the bound: the lowest mean cycle time of a row whose policy or label
// is `bound` with mean halts at most the row's (and success at least the row's).
void MarkFrontier(const std::string& bound, std::vector<FrontierRow>* rows);

// The same with the rows' `bound` flags as they are (e.g. read back from a CSV).
void MarkFront(std::vector<FrontierRow>* rows);

// Formats the rows as a Markdown table: the headline metrics of the metric table (kHeadlineView:
// cycle time and halts with 95% CIs, success), the front, the bound at equal or fewer halts and
// the gap to it (min and %).
std::string FrontierMarkdown(const std::vector<FrontierRow>& rows);

// Formats the rows as CSV (one row each; the headline metrics as KEY_mean and KEY_ci95, or KEY
// for a rate or sum; the bound columns empty where there is none).
std::string FrontierCsv(const std::vector<FrontierRow>& rows);

// Reads rows back from FrontierCsv text (for redrawing without evaluating again): labels,
// settings (short keys), means, CIs, success, front, bound and bound_min. Throws
// ConfigError naming `source`, the line and the problem.
std::vector<FrontierRow> ReadFrontierCsv(const std::string& text, const std::string& source);

}  // namespace hrc

#endif  // HRC_EVAL_FRONTIER_H_
