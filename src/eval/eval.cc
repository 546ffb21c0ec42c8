#include "hrc/eval/eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "hrc/base/thread_pool.h"

namespace hrc {
namespace {

nlohmann::ordered_json JsonSummary(const Summary& s) {
  return {{"mean", s.mean}, {"std", s.std}, {"ci95", s.ci95}};
}

// a metric's entry in the JSON: its summary, or its single number (an integer for a count)
nlohmann::ordered_json JsonMetric(const EpisodeMetric& m, const Summary& s) {
  if (m.aggregate == Aggregate::kMean) return JsonSummary(s);
  const double v = MetricValue(m, s);
  if (m.count && m.aggregate == Aggregate::kSum) return static_cast<long long>(v);
  return v;
}

}  // namespace

std::string FormatFixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

std::string FormatSignificant(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

int HardwareThreads() { return std::max(1u, std::thread::hardware_concurrency()); }

const Summary& EvalResult::Metric(std::string_view key) const {
  const int i = MetricIndex(key);
  if (i < 0 || i >= static_cast<int>(metrics.size())) {
    throw std::out_of_range("EvalResult: no metric '" + std::string(key) + "'");
  }
  return metrics[i];
}

Summary& EvalResult::Metric(std::string_view key) {
  return const_cast<Summary&>(static_cast<const EvalResult*>(this)->Metric(key));
}

double EvalResult::Value(std::string_view key) const {
  return MetricValue(MetricByKey(key), Metric(key));
}

void Summarize(EvalResult* r) {
  r->intent = {};
  r->calibration = {};
  for (const EpisodeStats& e : r->episodes) {
    for (int b = 0; b < kIntentBins; ++b) {
      r->intent[b].ticks += e.intent[b].ticks;
      r->intent[b].top1 += e.intent[b].top1;
      r->intent[b].posterior += e.intent[b].posterior;
    }
  }
  for (const FilterCalibration& e : r->calibrations) {
    FilterCalibration& c = r->calibration;
    for (int b = 0; b < kReliabilityBins; ++b) {
      c.zone[b].count += e.zone[b].count;
      c.zone[b].predicted += e.zone[b].predicted;
      c.zone[b].hits += e.zone[b].hits;
    }
    for (int b = 0; b < kTimeBins; ++b) {
      for (auto [into, from] :
           {std::pair{&c.arrival[b], &e.arrival[b]}, std::pair{&c.departure[b], &e.departure[b]}}) {
        into->count += from->count;
        into->predicted += from->predicted;
        into->observed += from->observed;
      }
    }
  }
  r->metrics.clear();
  for (const EpisodeMetric& m : MetricTable())
    r->metrics.push_back(SummarizeMetric(m, r->episodes));
}

OperatingPoint OperatingPointOf(const EvalResult& result) {
  return {result.Value(kCycleTimeMetric), result.Value(kHaltsMetric), result.Value(kSuccessMetric)};
}

std::vector<bool> ParetoFront(const std::vector<OperatingPoint>& points) {
  // only points that finish as many orders as the best one are candidates
  double best_success = 0;
  for (const OperatingPoint& p : points) best_success = std::max(best_success, p.success_rate);
  auto candidate = [&](const OperatingPoint& p) { return p.success_rate >= best_success - 1e-12; };
  const size_t n = points.size();
  std::vector<bool> front(n);
  for (size_t i = 0; i < n; ++i) {
    const OperatingPoint& a = points[i];
    front[i] = candidate(a);
    for (size_t k = 0; k < n && front[i]; ++k) {
      const OperatingPoint& b = points[k];
      if (k == i || !candidate(b)) continue;
      if (b.cycle_time_min <= a.cycle_time_min && b.halts <= a.halts &&
          (b.cycle_time_min < a.cycle_time_min || b.halts < a.halts)) {
        front[i] = false;
      }
    }
  }
  return front;
}

EvalResult Evaluate(const Config& config, const std::string& policy_name,
                    const PolicyFactory& make_policy, int episodes, uint64_t seed, int threads) {
  EvalResult result;
  result.policy = policy_name;
  result.physics = PhysicsName(config.env.physics);
  result.perception = PerceptionModeName(config.perception.mode);
  auto cell = CellModel::ForConfig(config.env);
  result.obs_dim = ObsDim(cell->cell(), config.perception.mode);
  result.num_actions = cell->cell().num_actions();
  result.cell = cell->cell().name();
  result.seed = seed;
  result.episodes.resize(episodes);
  result.calibrations.resize(episodes);
  auto planner = std::make_shared<const Planner>(cell, config.robot);
  auto start = std::chrono::steady_clock::now();
  if (threads <= 0) threads = HardwareThreads();
  ThreadPool pool(std::max(1, std::min(threads, episodes)));
  // each worker owns an Env and a policy, made on its first episode; episode i always uses
  // seed + i and writes only result.episodes[i]
  struct WorkerState {
    std::unique_ptr<Env> env;
    std::unique_ptr<Policy> policy;
  };
  std::vector<WorkerState> workers(pool.size());
  pool.ParallelFor(episodes, [&](int i, int worker) {
    WorkerState& mine = workers[worker];
    if (!mine.env) {
      mine.env = std::make_unique<Env>(cell, planner, config);
      mine.policy = make_policy();
    }
    result.episodes[i] =
        RunEpisode(mine.env.get(), mine.policy.get(), seed + static_cast<uint64_t>(i)).stats;
    result.calibrations[i] = mine.env->calibration();
  });
  Summarize(&result);
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::string MarkdownTable(const std::vector<EvalResult>& results, const std::string& label_header,
                          const std::vector<std::string>& labels) {
  if (!labels.empty() && labels.size() != results.size()) {
    throw std::invalid_argument("MarkdownTable: one label per result");
  }
  const std::vector<const EpisodeMetric*> columns = MetricsIn(kEvalTableView);
  std::ostringstream s;
  std::vector<std::string> leading = {"policy", "physics", "episodes"};
  if (!labels.empty()) leading.insert(leading.begin(), label_header);
  s << MetricTableHeader(leading, columns, {});
  for (size_t i = 0; i < results.size(); ++i) {
    const EvalResult& r = results[i];
    if (!labels.empty()) s << "| " << labels[i] << " ";
    s << "| " << r.policy << " | " << r.physics << " | " << r.episodes.size() << " |";
    for (const EpisodeMetric* m : columns) s << " " << MetricCell(*m, r.Metric(m->key)) << " |";
    s << "\n";
  }
  return s.str();
}

std::string IntentBinLabel(int bin) {
  if (bin == kIntentWorkingBin) return "working";
  if (bin == kIntentWalkBins - 1) return FormatFixed(bin * kIntentBinS, 1) + "+ s";
  return FormatFixed(bin * kIntentBinS, 1) + "-" + FormatFixed((bin + 1) * kIntentBinS, 1) + " s";
}

std::string IntentAccuracyMarkdown(const EvalResult& r) {
  std::ostringstream s;
  s << "| seconds before the human reaches its target | ticks | top-1 accuracy | mean posterior "
       "of the true zone |\n|---|---|---|---|\n";
  for (int b = 0; b < kIntentBins; ++b) {
    const IntentBin& x = r.intent[b];
    s << "| " << IntentBinLabel(b) << " | " << x.ticks << " | "
      << (x.ticks ? FormatFixed(x.top1_rate(), 3) : "-") << " | "
      << (x.ticks ? FormatFixed(x.mean_posterior(), 3) : "-") << " |\n";
  }
  return s.str();
}

namespace {

std::string Mean(double sum, long count, int digits) {
  return count ? FormatFixed(sum / count, digits) : "-";
}

std::string TimeBinLabel(int bin, double width) {
  if (bin == kTimeBins - 1) return FormatFixed(bin * width, 1) + "+ s";
  return FormatFixed(bin * width, 1) + "-" + FormatFixed((bin + 1) * width, 1) + " s";
}

void TimeTable(const char* what, const std::array<TimeBin, kTimeBins>& bins, double width,
               std::ostringstream* s) {
  *s << "| predicted seconds " << what << " | ticks | mean predicted (s) | mean observed (s) |\n"
     << "|---|---|---|---|\n";
  for (int b = 0; b < kTimeBins; ++b) {
    const TimeBin& x = bins[b];
    *s << "| " << TimeBinLabel(b, width) << " | " << x.count << " | "
       << Mean(x.predicted, x.count, 2) << " | " << Mean(x.observed, x.count, 2) << " |\n";
  }
}

}  // namespace

std::string CalibrationMarkdown(const EvalResult& r) {
  std::ostringstream s;
  s << "| stated probability of a zone (walking) | ticks × zones | mean stated | observed "
       "frequency |\n|---|---|---|---|\n";
  for (int b = 0; b < kReliabilityBins; ++b) {
    const ProbabilityBin& x = r.calibration.zone[b];
    s << "| " << FormatFixed(double(b) / kReliabilityBins, 1) << "-"
      << FormatFixed(double(b + 1) / kReliabilityBins, 1) << " | " << x.count << " | "
      << Mean(x.predicted, x.count, 3) << " | " << Mean(x.hits, x.count, 3) << " |\n";
  }
  s << "\n";
  TimeTable("to arrival (walking)", r.calibration.arrival, kArrivalBinS, &s);
  s << "\n";
  TimeTable("to leaving (working)", r.calibration.departure, kDepartureBinS, &s);
  return s.str();
}

std::string ToJson(const EvalResult& r) {
  // nlohmann/json escapes names and writes non-finite numbers as null: always valid JSON
  nlohmann::ordered_json j;
  j["policy"] = r.policy;
  j["episodes"] = r.episodes.size();
  j["seed"] = r.seed;
  j["env"] = {{"obs_dim", r.obs_dim},
              {"n_actions", r.num_actions},
              {"physics", r.physics},
              {"perception", r.perception}};
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const EpisodeMetric* m : MetricsIn(kJsonView))
    metrics[m->key] = JsonMetric(*m, r.Metric(m->key));
  j["metrics"] = metrics;
  if (r.perception == "tracked") {
    nlohmann::ordered_json bins = nlohmann::ordered_json::array();
    for (int b = 0; b < kIntentBins; ++b) {
      const IntentBin& x = r.intent[b];
      bins.push_back({{"bin", IntentBinLabel(b)},
                      {"ticks", x.ticks},
                      {"top1", x.top1_rate()},
                      {"mean_posterior", x.mean_posterior()}});
    }
    j["intent_accuracy"] = bins;
    nlohmann::ordered_json zone = nlohmann::ordered_json::array();
    for (const ProbabilityBin& x : r.calibration.zone) {
      zone.push_back({{"count", x.count},
                      {"mean_stated", x.count ? x.predicted / x.count : 0.0},
                      {"observed", x.count ? double(x.hits) / x.count : 0.0}});
    }
    auto times = [](const std::array<TimeBin, kTimeBins>& bins) {
      nlohmann::ordered_json out = nlohmann::ordered_json::array();
      for (const TimeBin& x : bins) {
        out.push_back({{"count", x.count},
                       {"mean_predicted_s", x.count ? x.predicted / x.count : 0.0},
                       {"mean_observed_s", x.count ? x.observed / x.count : 0.0}});
      }
      return out;
    };
    j["calibration"] = {{"zone_reliability", zone},
                        {"arrival", times(r.calibration.arrival)},
                        {"departure", times(r.calibration.departure)}};
  }
  j["wall_s"] = r.wall_s;
  return j.dump(2) + "\n";
}

std::string ToCsv(const EvalResult& r) {
  const std::vector<const EpisodeMetric*> columns = MetricsIn(kEpisodeCsvView);
  std::ostringstream s;
  s << "policy,physics,seed";
  for (const EpisodeMetric* m : columns) s << ',' << m->episode_column;
  s << '\n';
  for (size_t i = 0; i < r.episodes.size(); ++i) {
    const EpisodeStats& e = r.episodes[i];
    s << r.policy << ',' << r.physics << ',' << r.seed + i;
    for (const EpisodeMetric* m : columns) {
      const double v = m->value(e);
      s << ',';
      if (m->count) {
        s << static_cast<long long>(v);
      } else {
        s << v;
      }
    }
    s << '\n';
  }
  return s.str();
}

}  // namespace hrc
