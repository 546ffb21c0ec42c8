#include "hrc/eval/sweep.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include "hrc/base/thread_pool.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/motion.h"

namespace hrc {
namespace {

std::string Number(double v) { return FormatSignificant(v, 10); }

bool ParseNumber(const std::string& text, double* out) {
  char* end = nullptr;
  *out = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && std::isfinite(*out);
}

}  // namespace

SweepAxis ParseSweepAxis(const std::string& spec, const Config& base) {
  const std::string where = "--sweep '" + spec + "'";
  size_t eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(where + ": expected key=start:stop:step, e.g. ssm.v_human=1.0:2.0:0.25");
  }
  SweepAxis axis;
  axis.key = spec.substr(0, eq);
  std::vector<std::string> parts;
  std::stringstream range(spec.substr(eq + 1));
  for (std::string part; std::getline(range, part, ':');) parts.push_back(part);
  double start, stop, step;
  if (parts.size() != 3 || !ParseNumber(parts[0], &start) || !ParseNumber(parts[1], &stop) ||
      !ParseNumber(parts[2], &step)) {
    throw ConfigError(where + ": expected key=start:stop:step with three numbers");
  }
  if (!(step > 0) || stop < start) {
    throw ConfigError(where + ": needs step > 0 and start <= stop");
  }
  double count = std::floor((stop - start) / step + 1e-9) + 1;
  if (count > 1000) throw ConfigError(where + ": " + Number(count) + " values, at most 1000");
  for (int i = 0; i < static_cast<int>(count); ++i) {
    double v = start + i * step;
    v = std::round(v * 1e9) / 1e9;  // 0.1 + 2 * 0.1 is 0.3, not 0.30000000000000004
    Config probe = base;
    SetConfigKey("--sweep", axis.key, Number(v), &probe);  // names the key and its range
    axis.values.push_back(v);
  }
  return axis;
}

std::string ShortKey(const std::string& key) {
  const size_t dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string SweepPoint::Label() const {
  std::string label;
  for (const auto& [key, value] : settings) {
    if (!label.empty()) label += ' ';
    label += ShortKey(key) + '=' + Number(value);
  }
  return label;
}

std::vector<SweepPoint> SweepGrid(const std::vector<SweepAxis>& axes) {
  std::vector<SweepPoint> grid(1);
  for (const SweepAxis& axis : axes) {
    std::vector<SweepPoint> next;
    for (const SweepPoint& p : grid) {
      for (double v : axis.values) {
        SweepPoint q = p;
        q.settings.emplace_back(axis.key, v);
        next.push_back(q);
      }
    }
    grid = std::move(next);
  }
  return grid;
}

Config ApplyPoint(const Config& base, const SweepPoint& point) {
  Config c = base;
  for (const auto& [key, value] : point.settings) SetConfigKey("--sweep", key, Number(value), &c);
  Validate(c);
  return c;
}

void CheckSweep(const Config& base, const std::vector<SweepPoint>& grid) {
  auto cell = CellModel::ForConfig(base.env);
  for (const SweepPoint& point : grid) {
    const Config c = ApplyPoint(base, point);
    Env env(cell, std::make_shared<const Planner>(cell, c.robot), c);
  }
}

std::vector<SweepRow> RunSweep(const Config& base, const std::vector<SweepPolicy>& policies,
                               const std::vector<SweepPoint>& grid, int episodes, uint64_t seed,
                               int threads, const std::function<void(int, int)>& progress) {
  const int n_points = static_cast<int>(grid.size());
  const int n_policies = static_cast<int>(policies.size());
  std::vector<Config> configs;
  for (const SweepPoint& p : grid) configs.push_back(ApplyPoint(base, p));

  // the cell is shared; a planner per point (a swept key may change the robot's limits)
  auto cell = CellModel::ForConfig(base.env);
  std::vector<std::shared_ptr<const Planner>> planners;
  for (const Config& c : configs)
    planners.push_back(std::make_shared<const Planner>(cell, c.robot));

  std::vector<SweepRow> rows;
  for (const SweepPolicy& policy : policies) {
    for (int k = 0; k < n_points; ++k) {
      SweepRow row;
      row.policy = policy.name;
      row.point = grid[k];
      row.result.policy = policy.name;
      row.result.physics = PhysicsName(configs[k].env.physics);
      row.result.seed = seed;
      row.result.episodes.resize(episodes);
      rows.push_back(std::move(row));
    }
  }

  // jobs in (policy, point, episode) order: indices are handed out in order, so a worker
  // mostly keeps its env while the point stays
  const int jobs = n_policies * n_points * episodes;
  if (threads <= 0) threads = HardwareThreads();
  ThreadPool pool(std::max(1, std::min(threads, jobs)));
  struct WorkerState {
    std::unique_ptr<Env> env;
    int env_point = -1;
    std::vector<std::unique_ptr<Policy>> policies;  // made on first use
  };
  std::vector<WorkerState> workers(pool.size());
  for (WorkerState& w : workers) w.policies.resize(n_policies);
  std::atomic<int> done{0};
  pool.ParallelFor(jobs, [&](int j, int worker) {
    WorkerState& mine = workers[worker];
    const int row = j / episodes, episode = j % episodes;
    const int p = row / n_points, k = row % n_points;
    if (k != mine.env_point) {
      mine.env = std::make_unique<Env>(cell, planners[k], configs[k]);
      mine.env_point = k;
    }
    if (!mine.policies[p]) mine.policies[p] = policies[p].make();
    rows[row].result.episodes[episode] =
        RunEpisode(mine.env.get(), mine.policies[p].get(), seed + static_cast<uint64_t>(episode))
            .stats;
    const int finished = ++done;
    if (progress) progress(finished, jobs);
  });
  for (SweepRow& row : rows) Summarize(&row.result);
  MarkParetoFronts(&rows);
  return rows;
}

void MarkParetoFronts(std::vector<SweepRow>* rows) {
  // each policy's rows, in row order, form one front
  std::map<std::string, std::vector<size_t>> of_policy;
  for (size_t i = 0; i < rows->size(); ++i) of_policy[(*rows)[i].policy].push_back(i);
  for (const auto& [policy, indices] : of_policy) {
    std::vector<OperatingPoint> points;
    for (size_t i : indices) points.push_back(OperatingPointOf((*rows)[i].result));
    const std::vector<bool> front = ParetoFront(points);
    for (size_t j = 0; j < indices.size(); ++j) (*rows)[indices[j]].pareto = front[j];
  }
}

std::string SweepCsv(const std::vector<SweepRow>& rows, const std::vector<SweepAxis>& axes) {
  const std::vector<const EpisodeMetric*> columns = MetricsIn(kSweepCsvView);
  std::ostringstream s;
  s << "policy,physics";
  for (const SweepAxis& axis : axes) s << "," << axis.key;
  s << ",episodes";
  for (const EpisodeMetric* m : columns) {
    if (m->aggregate == Aggregate::kMean) {
      s << "," << m->key << "_mean," << m->key << "_std," << m->key << "_ci95";
    } else {
      s << "," << m->key;
    }
  }
  s << ",pareto\n";
  for (const SweepRow& row : rows) {
    const EvalResult& r = row.result;
    s << row.policy << "," << r.physics;
    for (const auto& setting : row.point.settings) s << "," << Number(setting.second);
    s << "," << r.episodes.size();
    for (const EpisodeMetric* m : columns) {
      const Summary& v = r.Metric(m->key);
      if (m->aggregate == Aggregate::kMean) {
        s << "," << Number(v.mean) << "," << Number(v.std) << "," << Number(v.ci95);
      } else if (m->count && m->aggregate == Aggregate::kSum) {
        s << "," << static_cast<long long>(v.sum);
      } else {
        s << "," << Number(MetricValue(*m, v));
      }
    }
    s << "," << (row.pareto ? 1 : 0) << "\n";
  }
  return s.str();
}

std::string SweepMarkdown(const std::vector<SweepRow>& rows) {
  const std::vector<const EpisodeMetric*> columns = MetricsIn(kHeadlineView);
  std::ostringstream s;
  s << MetricTableHeader({"policy", "setting"}, columns, {"Pareto"});
  for (const SweepRow& row : rows) {
    const EvalResult& r = row.result;
    s << "| " << row.policy << " | " << row.point.Label() << " |";
    for (const EpisodeMetric* m : columns) s << " " << MetricCell(*m, r.Metric(m->key)) << " |";
    s << " " << (row.pareto ? "front" : "") << " |\n";
  }
  return s.str();
}

}  // namespace hrc
