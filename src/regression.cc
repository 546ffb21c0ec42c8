#include "hrc/regression.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hrc/file_io.h"
#include "hrc/policy.h"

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
  if (MakePolicy(entry.policy)) return entry.policy;
  std::filesystem::path p(entry.policy);
  if (p.is_absolute()) return entry.policy;
  return (std::filesystem::path(path).parent_path() / p).lexically_normal().string();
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
  b.seed = static_cast<uint64_t>(ReadNumber(root, "seed", where, 0, 1e15));
  b.episodes = static_cast<int>(ReadNumber(root, "episodes", where, 1, 10000));
  YAML::Node tol = root["tolerance"];
  if (!tol || !tol.IsMap())
    throw ConfigError(path + ": key 'tolerance' expects a mapping, missing");
  b.cycle_time_min = ReadTolerance(tol, path, "cycle_time_min");
  b.halts = ReadTolerance(tol, path, "halts");
  b.success_rate = ReadTolerance(tol, path, "success_rate");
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
    entry.expected.cycle_time_min = ReadNumber(e, "cycle_time_min", at, 0, 1e4);
    entry.expected.halts = ReadNumber(e, "halts", at, 0, 1e4);
    entry.expected.success_rate = ReadNumber(e, "success_rate", at, 0, 1);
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
    << "#   build/hrc_eval --baseline tests/regression/baseline.yaml --bless\n"
    << "# A metric fails when |now - baseline| > max(abs, rel * |baseline|).\n"
    << "seed: " << b.seed << "\n"
    << "episodes: " << b.episodes << "\n"
    << "tolerance:\n";
  tol("cycle_time_min", b.cycle_time_min);
  tol("halts", b.halts);
  tol("success_rate", b.success_rate);
  s << "entries:\n";
  for (const BaselineEntry& e : b.entries) {
    s << "  - policy: " << e.policy << "\n"
      << "    physics: " << PhysicsName(e.physics) << "\n"
      << "    cycle_time_min: " << Number(e.expected.cycle_time_min) << "\n"
      << "    halts: " << Number(e.expected.halts) << "\n"
      << "    success_rate: " << Number(e.expected.success_rate) << "\n";
  }
  return s.str();
}

std::vector<EntryCheck> CheckBaseline(const Baseline& b, const Config& config,
                                      const PolicyResolver& resolve, int threads,
                                      const std::string& physics_only) {
  std::vector<EntryCheck> checks;
  for (const BaselineEntry& entry : b.entries) {
    if (!physics_only.empty() && physics_only != PhysicsName(entry.physics)) continue;
    Config c = config;
    c.env.physics = entry.physics;
    EvalResult r =
        Evaluate(c, entry.policy, resolve(b.ResolvePolicyPath(entry)), b.episodes, b.seed, threads);
    EntryCheck check;
    check.entry = entry;
    check.now = {r.cycle_time_min.mean, r.halts.mean, r.success_rate};
    auto compare = [&](const char* metric, double old_value, double now, const Tolerance& t) {
      MetricCheck m{metric, old_value, now, t.Allowed(old_value), true};
      m.ok = std::fabs(now - old_value) <= m.allowed + 1e-9;
      check.metrics.push_back(m);
    };
    compare("cycle_time_min", entry.expected.cycle_time_min, check.now.cycle_time_min,
            b.cycle_time_min);
    compare("halts", entry.expected.halts, check.now.halts, b.halts);
    compare("success_rate", entry.expected.success_rate, check.now.success_rate, b.success_rate);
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
