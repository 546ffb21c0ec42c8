#include "hrc/eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "hrc/thread_pool.h"

namespace hrc {
namespace {

// two-sided 95% Student t quantiles for 1..30 degrees of freedom
double TQuantile(int dof) {
  static const double t[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306,
                               2.262,  2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
                               2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
                               2.060,  2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return 0;
  return dof <= 30 ? t[dof - 1] : 1.96 + 2.4 / dof;
}

std::string Cell(const Summary& s, int digits) {
  return FormatFixed(s.mean, digits) + " ± " + FormatFixed(s.ci95, digits);
}

nlohmann::ordered_json JsonSummary(const Summary& s) {
  return {{"mean", s.mean}, {"std", s.std}, {"ci95", s.ci95}};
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

Summary Summarize(const std::vector<double>& v) {
  Summary s;
  const size_t n = v.size();
  s.n = n;
  if (n == 0) return s;
  for (double x : v) s.mean += x;
  s.mean /= n;
  if (n > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / (n - 1));
    s.ci95 = TQuantile(static_cast<int>(n) - 1) * s.std / std::sqrt(double(n));
  }
  return s;
}

void Summarize(EvalResult* r) {
  std::vector<double> cycle, halts, halted, slowed, sep, waits, tools, ret, opposite;
  int success = 0;
  r->physics_faults = 0;
  r->intent = {};
  for (const EpisodeStats& e : r->episodes) {
    for (int b = 0; b < kIntentBins; ++b) {
      r->intent[b].ticks += e.intent[b].ticks;
      r->intent[b].top1 += e.intent[b].top1;
      r->intent[b].posterior += e.intent[b].posterior;
    }
    cycle.push_back(e.sim_s / 60);
    halts.push_back(e.halts);
    halted.push_back(e.halted_s);
    slowed.push_back(e.slowed_s);
    sep.push_back(e.min_separation_m);
    waits.push_back(e.waits);
    tools.push_back(e.tool_changes);
    ret.push_back(e.episode_return);
    if (e.bench_actions > 0) opposite.push_back(double(e.opposite_side_actions) / e.bench_actions);
    success += e.success;
    r->physics_faults += e.physics_fault;
  }
  r->cycle_time_min = Summarize(cycle);
  r->halts = Summarize(halts);
  r->halted_s = Summarize(halted);
  r->slowed_s = Summarize(slowed);
  r->min_separation_m = Summarize(sep);
  r->waits = Summarize(waits);
  r->tool_changes = Summarize(tools);
  r->episode_return = Summarize(ret);
  r->opposite_side_share = Summarize(opposite);
  r->success_rate = r->episodes.empty() ? 0 : double(success) / r->episodes.size();
}

EpisodeStats RunEpisode(Env* env, Policy* policy, uint64_t seed) {
  policy->Reset(seed);
  ResetResult rr = env->Reset(seed);
  Observation obs = rr.obs;
  ActionMask mask = rr.action_mask;
  while (!env->done()) {
    StepResult st = env->Step(policy->Act(*env, obs, mask));
    obs = st.obs;
    mask = st.action_mask;
  }
  return env->stats();
}

EvalResult Evaluate(const Config& config, const std::string& policy_name,
                    const PolicyFactory& make_policy, int episodes, uint64_t seed, int threads) {
  EvalResult result;
  result.policy = policy_name;
  result.physics = PhysicsName(config.env.physics);
  result.perception = PerceptionModeName(config.perception.mode);
  result.obs_dim = ObsDim(config.perception.mode);
  result.seed = seed;
  result.episodes.resize(episodes);
  auto cell = CellModel::Load(config.env.mjcf);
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
        RunEpisode(mine.env.get(), mine.policy.get(), seed + static_cast<uint64_t>(i));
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
  std::ostringstream s;
  if (!labels.empty()) s << "| " << label_header << " ";
  s << "| policy | physics | episodes | cycle time (min) | halts / episode | halted (s) | slowed "
       "(s) "
       "| min separation (m) | waits | tool changes | opposite side | success |\n";
  if (!labels.empty()) s << "|---";
  s << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i < results.size(); ++i) {
    const EvalResult& r = results[i];
    if (!labels.empty()) s << "| " << labels[i] << " ";
    s << "| " << r.policy << " | " << r.physics << " | " << r.episodes.size() << " | "
      << Cell(r.cycle_time_min, 2) << " | " << Cell(r.halts, 2) << " | " << Cell(r.halted_s, 1)
      << " | " << Cell(r.slowed_s, 1) << " | " << Cell(r.min_separation_m, 3) << " | "
      << Cell(r.waits, 1) << " | " << Cell(r.tool_changes, 1) << " | "
      << (r.opposite_side_share.n ? FormatFixed(r.opposite_side_share.mean, 2) : "-") << " | "
      << FormatFixed(100 * r.success_rate, 0) << "% |\n";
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

std::string ToJson(const EvalResult& r) {
  // nlohmann/json escapes names and writes non-finite numbers as null: always valid JSON
  nlohmann::ordered_json j;
  j["policy"] = r.policy;
  j["episodes"] = r.episodes.size();
  j["seed"] = r.seed;
  j["env"] = {{"obs_dim", r.obs_dim},
              {"n_actions", kNumActions},
              {"physics", r.physics},
              {"perception", r.perception}};
  j["metrics"] = {{"cycle_time_min", JsonSummary(r.cycle_time_min)},
                  {"halts", JsonSummary(r.halts)},
                  {"halted_s", JsonSummary(r.halted_s)},
                  {"slowed_s", JsonSummary(r.slowed_s)},
                  {"min_separation_m", JsonSummary(r.min_separation_m)},
                  {"waits", JsonSummary(r.waits)},
                  {"tool_changes", JsonSummary(r.tool_changes)},
                  {"episode_return", JsonSummary(r.episode_return)},
                  {"opposite_side_share", JsonSummary(r.opposite_side_share)},
                  {"success_rate", r.success_rate},
                  {"physics_faults", r.physics_faults}};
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
  }
  j["wall_s"] = r.wall_s;
  return j.dump(2) + "\n";
}

std::string ToCsv(const EvalResult& r) {
  std::ostringstream s;
  s << "policy,physics,seed,cycle_time_min,halts,halted_s,slowed_s,min_separation_m,waits,wait_s,"
       "tool_changes,redundant_tool_changes,decisions,opposite_side_actions,bench_actions,"
       "productive_actions,"
       "episode_return,success,physics_fault\n";
  for (size_t i = 0; i < r.episodes.size(); ++i) {
    const EpisodeStats& e = r.episodes[i];
    s << r.policy << ',' << r.physics << ',' << r.seed + i << ',' << e.sim_s / 60 << ',' << e.halts
      << ',' << e.halted_s << ',' << e.slowed_s << ',' << e.min_separation_m << ',' << e.waits
      << ',' << e.wait_s << ',' << e.tool_changes << ',' << e.redundant_tool_changes << ','
      << e.decisions << ',' << e.opposite_side_actions << ',' << e.bench_actions << ','
      << e.productive_actions << ',' << e.episode_return << ',' << e.success << ','
      << e.physics_fault << '\n';
  }
  return s.str();
}

}  // namespace hrc
