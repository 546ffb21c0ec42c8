// Parameter sweeps: evaluate policies over a grid of one or two config keys (e.g. SSM
// parameters) and find each policy's Pareto front of cycle time against halts.
#ifndef HRC_EVAL_SWEEP_H_
#define HRC_EVAL_SWEEP_H_

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/eval/eval.h"

namespace hrc {

// One swept key and its values start, start + step, ..., up to stop.
struct SweepAxis {
  std::string key;
  std::vector<double> values;
};

// Parses "key=start:stop:step" (start <= stop, step > 0, at most 1000 values). Every value is
// checked against the config schema on a copy of `base`. Throws ConfigError naming the spec.
SweepAxis ParseSweepAxis(const std::string& spec, const Config& base);

// Returns `key` without its section, e.g. "v_human" for "ssm.v_human" (for labels).
std::string ShortKey(const std::string& key);

// One grid point: a value for each swept key.
struct SweepPoint {
  std::vector<std::pair<std::string, double>> settings;
  // Returns e.g. "v_human=1.2 t_stop=0.3" (keys without their section).
  std::string Label() const;
};

// Returns the grid of `axes` (first axis slowest).
std::vector<SweepPoint> SweepGrid(const std::vector<SweepAxis>& axes);

// Returns `base` with the settings of `point` applied and validated. Throws ConfigError.
Config ApplyPoint(const Config& base, const SweepPoint& point);

// Builds the cell once and one environment per grid point (hrc::CheckEnvironment), so that a
// point whose config the cell, the stopping table or the human trace does not fit (e.g. a swept
// ssm.t_stop other than the table's) is refused before any point runs. Throws ConfigError or
// ModelError.
void CheckSweep(const Config& base, const std::vector<SweepPoint>& grid);

// A policy to sweep: its name (for tables) and how to make one per worker.
struct SweepPolicy {
  std::string name;
  PolicyFactory make;
};

// The evaluation of one policy at one grid point.
struct SweepRow {
  std::string policy;
  SweepPoint point;
  EvalResult result;
  bool pareto = false;  // on this policy's Pareto front (cycle time and halts, both minimized)
};

// Evaluates every policy at every point of `grid` over `episodes` seeded episodes (seed,
// seed + 1, ...: the same seeds at every point). All (policy, point, episode) jobs share one
// pool of `threads` workers (0: all cores); results do not depend on the thread count.
// `progress` (if set) is called from worker threads with the number of episodes done.
std::vector<SweepRow> RunSweep(const Config& base, const std::vector<SweepPolicy>& policies,
                               const std::vector<SweepPoint>& grid, int episodes, uint64_t seed,
                               int threads, const std::function<void(int, int)>& progress = {});

// Marks the rows on their policy's Pareto front of (mean cycle time, mean halts), among the
// rows whose success rate equals the policy's best (a setting that leaves more orders
// unfinished is not an operating point, however few halts it has).
void MarkParetoFronts(std::vector<SweepRow>* rows);

// Formats rows as CSV: one row per (policy, point) with the metrics of the metric table's
// kSweepCsvView (a mean's mean, std and ci95; a rate or sum as one number).
std::string SweepCsv(const std::vector<SweepRow>& rows, const std::vector<SweepAxis>& axes);

// Formats the rows as a Markdown table (the headline metrics, kHeadlineView), each policy's
// Pareto-front rows marked "front".
std::string SweepMarkdown(const std::vector<SweepRow>& rows);

}  // namespace hrc

#endif  // HRC_EVAL_SWEEP_H_
