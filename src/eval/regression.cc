#include "hrc/eval/regression.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hrc/base/file_io.h"
#include "hrc/env/policy.h"
#include "hrc/twin/cell.h"

namespace hrc {
namespace {

std::string Number(double v) { return FormatSignificant(v, 6); }

// reads a required number at `key` of `node` within [lo, hi]
double ReadNumber(const YAML::Node& node, const std::string& key, const std::string& where,
                  double lo, double hi) {
  YAML::Node v = node[key];
  double x = 0;
  bool ok = v && v.IsScalar();
  if (ok) {
    try {
      x = v.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok || !(x >= lo && x <= hi)) {
    throw ConfigError(where + key + "' expects a number in [" + Number(lo) + ", " + Number(hi) +
                      "]" + (v ? "" : ", missing"));
  }
  return x;
}

// the largest value a baseline accepts for `m`: 1 for a rate, else 10000
double MaxValue(const EpisodeMetric& m) { return m.aggregate == Aggregate::kRate ? 1 : 1e4; }

Tolerance ReadTolerance(const YAML::Node& node, const std::string& file, const std::string& key) {
  std::string where = file + ": key 'tolerance." + key + ".";
  if (!node[key] || !node[key].IsMap()) {
    throw ConfigError(file + ": key 'tolerance." + key + "' expects {abs: A, rel: R}, missing");
  }
  return {ReadNumber(node[key], "abs", where, 0, 1e6), ReadNumber(node[key], "rel", where, 0, 10)};
}

}  // namespace

double Tolerance::Allowed(double baseline) const {
  return std::max(abs, rel * std::fabs(baseline));
}

bool EntryCheck::ok() const {
  for (const MetricCheck& m : metrics) {
    if (!m.ok) return false;
  }
  return true;
}

std::string Baseline::ResolvePolicyPath(const BaselineEntry& entry) const {
  std::filesystem::path p(entry.policy);
  if (p.is_absolute()) return entry.policy;
  const std::string relative =
      (std::filesystem::path(path).parent_path() / p).lexically_normal().string();
  // a path (it has a folder, or names something next to the file); else a policy name, which
  // the registry resolves
  const bool is_path = entry.policy.find('/') != std::string::npos ||
                       (!entry.policy.empty() && KindOfPath(relative) != PathKind::kMissing);
  return is_path ? relative : entry.policy;
}

Baseline LoadBaseline(const std::string& path) {
  YAML::Node root;
  std::string text;
  try {
    text = ReadFile(path, "baseline file");
  } catch (const IoError& e) {
    throw ConfigError(e.what());  // a baseline that cannot be read is bad input
  }
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " +
                      e.msg);
  }
  if (!root.IsMap()) throw ConfigError(path + ": expected a mapping at the top level");
  Baseline b;
  b.path = path;
  std::string where = path + ": key '";
  if (root["cell"]) {
    if (!root["cell"].IsScalar() || root["cell"].Scalar().empty()) {
      throw ConfigError(path + ": key 'cell' expects the name of the cell the baseline is of");
    }
    b.cell = root["cell"].Scalar();
  }
  b.seed = static_cast<uint64_t>(ReadNumber(root, "seed", where, 0, 1e15));
  b.episodes = static_cast<int>(ReadNumber(root, "episodes", where, 1, 10000));
  YAML::Node tol = root["tolerance"];
  if (!tol || !tol.IsMap())
    throw ConfigError(path + ": key 'tolerance' expects a mapping, missing");
  const std::vector<const EpisodeMetric*> metrics = MetricsIn(kHeadlineView);
  for (const EpisodeMetric* m : metrics) b.tolerance[m->key] = ReadTolerance(tol, path, m->key);
  YAML::Node entries = root["entries"];
  if (!entries || !entries.IsSequence() || entries.size() == 0) {
    throw ConfigError(path + ": key 'entries' expects a non-empty list");
  }
  for (size_t i = 0; i < entries.size(); ++i) {
    const YAML::Node& e = entries[i];
    std::string at = path + ": key 'entries[" + std::to_string(i) + "].";
    BaselineEntry entry;
    if (!e["policy"] || !e["policy"].IsScalar()) {
      throw ConfigError(at + "policy' expects a policy name or checkpoint path, missing");
    }
    entry.policy = e["policy"].Scalar();
    std::string physics = e["physics"] && e["physics"].IsScalar() ? e["physics"].Scalar() : "";
    if (physics == "dynamic") {
      entry.physics = Physics::kDynamic;
    } else if (physics == "kinematic") {
      entry.physics = Physics::kKinematic;
    } else {
      throw ConfigError(at + "physics' expects dynamic | kinematic, got '" + physics + "'");
    }
    for (const EpisodeMetric* m : metrics) {
      entry.expected[m->key] = ReadNumber(e, m->key, at, 0, MaxValue(*m));
    }
    b.entries.push_back(entry);
  }
  return b;
}

std::string BaselineYaml(const Baseline& b) {
  std::ostringstream s;
  auto tol = [&](const char* key, const Tolerance& t) {
    s << "  " << key << ": {abs: " << Number(t.abs) << ", rel: " << Number(t.rel) << "}\n";
  };
  s << "# Regression baseline: expected means over fixed seeds. Checked by `ctest -L regression`\n"
    << "# (hrc_eval --baseline THIS_FILE); after an intended change, re-bless with\n"
    << (b.cell == "palletizing"
            ? std::string("#   build/hrc_eval --baseline tests/regression/baseline.yaml --bless\n")
            : "#   build/hrc_eval --baseline " + b.path + " --bless --set env.cell=(the " + b.cell +
                  " cell's description)\n")
    << "# A metric fails when |now - baseline| > max(abs, rel * |baseline|).\n"
    << (b.cell == "palletizing" ? std::string() : "cell: " + b.cell + "\n") << "seed: " << b.seed
    << "\n"
    << "episodes: " << b.episodes << "\n"
    << "tolerance:\n";
  const std::vector<const EpisodeMetric*> metrics = MetricsIn(kHeadlineView);
  for (const EpisodeMetric* m : metrics) tol(m->key, b.tolerance.at(m->key));
  s << "entries:\n";
  for (const BaselineEntry& e : b.entries) {
    s << "  - policy: " << e.policy << "\n"
      << "    physics: " << PhysicsName(e.physics) << "\n";
    for (const EpisodeMetric* m : metrics) {
      s << "    " << m->key << ": " << Number(e.expected.at(m->key)) << "\n";
    }
  }
  return s.str();
}

std::vector<EntryCheck> CheckBaseline(const Baseline& b, const Config& config,
                                      const PolicyResolver& resolve, int threads,
                                      const std::string& physics_only) {
  const std::string cell = Cell::Load(config.env.cell)->name();
  if (cell != b.cell) {
    throw ConfigError(b.path + ": a baseline of cell '" + b.cell + "', this run's cell is '" +
                      cell + "' (env.cell); evaluate it on its cell");
  }
  std::vector<EntryCheck> checks;
  for (const BaselineEntry& entry : b.entries) {
    if (!physics_only.empty() && physics_only != PhysicsName(entry.physics)) continue;
    Config c = config;
    c.env.physics = entry.physics;
    EvalResult r =
        Evaluate(c, entry.policy, resolve(b.ResolvePolicyPath(entry)), b.episodes, b.seed, threads);
    EntryCheck check;
    check.entry = entry;
    for (const EpisodeMetric* metric : MetricsIn(kHeadlineView)) {
      const double old_value = entry.expected.at(metric->key), now = r.Value(metric->key);
      check.now[metric->key] = now;
      MetricCheck m{metric->key, old_value, now, b.tolerance.at(metric->key).Allowed(old_value),
                    true};
      m.ok = std::fabs(now - old_value) <= m.allowed + 1e-9;
      check.metrics.push_back(m);
    }
    checks.push_back(check);
  }
  return checks;
}

std::string RegressionReport(const std::vector<EntryCheck>& checks) {
  std::ostringstream s;
  s << "| policy | physics | metric | baseline | now | change | allowed | status |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (const EntryCheck& c : checks) {
    for (const MetricCheck& m : c.metrics) {
      char change[32];
      std::snprintf(change, sizeof change, "%+.3f", m.now - m.baseline);
      s << "| " << c.entry.policy << " | " << PhysicsName(c.entry.physics) << " | " << m.metric
        << " | " << Number(m.baseline) << " | " << Number(m.now) << " | " << change << " | ±"
        << Number(m.allowed) << " | " << (m.ok ? "ok" : "REGRESSION") << " |\n";
    }
  }
  return s.str();
}

Baseline Bless(const Baseline& baseline, const std::vector<EntryCheck>& checks) {
  Baseline b = baseline;
  for (BaselineEntry& e : b.entries) {
    for (const EntryCheck& c : checks) {
      if (c.entry.policy == e.policy && c.entry.physics == e.physics) e.expected = c.now;
    }
  }
  return b;
}

}  // namespace hrc
