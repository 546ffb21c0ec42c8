// Regression checks: expected metrics of fixed policies on fixed seeds, with tolerances, and
// the comparison of a fresh evaluation against them.
#ifndef HRC_EVAL_REGRESSION_H_
#define HRC_EVAL_REGRESSION_H_

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/eval/eval.h"

namespace hrc {

// A metric passes when |now - baseline| <= max(abs, rel * |baseline|).
struct Tolerance {
  double abs = 0;
  double rel = 0;
  double Allowed(double baseline) const;
};

// The metrics a baseline records for one policy in one fidelity mode: each headline metric of
// the metric table (kHeadlineView) by key, as its single number over the episodes (MetricValue:
// a mean, or a rate).
using BaselineMetrics = std::map<std::string, double>;

struct BaselineEntry {
  std::string policy;  // a baseline name, or a checkpoint / run folder relative to the file
  Physics physics = Physics::kKinematic;
  BaselineMetrics expected;
};

// A baseline file (YAML; see tests/regression/baseline.yaml).
struct Baseline {
  std::string path;
  std::string cell = "palletizing";  // the cell it was blessed on (key `cell`; checked)
  uint64_t seed = 0;
  int episodes = 0;
  std::map<std::string, Tolerance> tolerance;  // by headline metric key
  std::vector<BaselineEntry> entries;
  // Returns `entry.policy` as a path usable from the working directory when it is not a
  // baseline name (paths in the file are relative to the file's folder).
  std::string ResolvePolicyPath(const BaselineEntry& entry) const;
};

// Reads a baseline file. Throws ConfigError naming the file and key for anything missing,
// mistyped or out of range.
Baseline LoadBaseline(const std::string& path);

// Formats `baseline` as YAML (what --bless writes).
std::string BaselineYaml(const Baseline& baseline);

// One metric of one entry, compared.
struct MetricCheck {
  std::string metric;
  double baseline = 0, now = 0, allowed = 0;
  bool ok = true;
};

// One entry, evaluated now and compared.
struct EntryCheck {
  BaselineEntry entry;
  BaselineMetrics now;
  std::vector<MetricCheck> metrics;
  bool ok() const;
};

// Makes a policy factory for a policy of the baseline (a name or a resolved path).
using PolicyResolver = std::function<PolicyFactory(const std::string& policy)>;

// Evaluates every entry (optionally only those in `physics_only`, e.g. "kinematic"; empty: all)
// on `config` with the entry's fidelity mode, over the baseline's seeds, and compares.
std::vector<EntryCheck> CheckBaseline(const Baseline& baseline, const Config& config,
                                      const PolicyResolver& resolve, int threads,
                                      const std::string& physics_only = "");

// Formats the checks as a Markdown table of old vs new, failures marked REGRESSION.
std::string RegressionReport(const std::vector<EntryCheck>& checks);

// Returns `baseline` with the measured values of `checks` as its new expectations.
Baseline Bless(const Baseline& baseline, const std::vector<EntryCheck>& checks);

}  // namespace hrc

#endif  // HRC_EVAL_REGRESSION_H_
