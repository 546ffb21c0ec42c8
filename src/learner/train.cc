#include "hrc/train.h"

#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hrc/ppo.h"
#include "hrc/vec_env.h"

namespace hrc {
namespace {

namespace fs = std::filesystem;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const char* kMetricsHeader =
    "update,timesteps,ep_reward_mean,ep_length_mean,ep_halts_mean,ep_cycle_time_min_mean,"
    "ep_success_rate,episodes,policy_loss,value_loss,entropy,approx_kl,clip_fraction,"
    "explained_variance,learning_rate,epochs,collect_s,update_s,steps_per_s\n";

// keeps the header and the rows of updates <= `last_update`
std::string TrimMetrics(const std::string& text, int last_update) {
  std::istringstream in(text);
  std::string line, out;
  std::getline(in, line);
  out = kMetricsHeader;
  while (std::getline(in, line)) {
    if (!line.empty() && std::stoi(line.substr(0, line.find(','))) <= last_update) {
      out += line + "\n";
    }
  }
  return out;
}

std::string Clock(double s) {
  char buf[32];
  int t = static_cast<int>(s);
  std::snprintf(buf, sizeof(buf), "%d:%02d", t / 60, t % 60);
  return buf;
}

}  // namespace

TrainResult Train(const TrainOptions& options) {
  const double start = Now();
  TrainResult result;
  TrainOptions o = options;
  fs::path dir = o.out_dir;
  result.run_dir = dir.string();
  fs::path ckpt = dir / "checkpoint.pt";
  if (o.resume) {
    // a resumed run keeps its own config, environments and seed
    if (!fs::exists(ckpt)) throw CheckpointError(ckpt.string() + ": no checkpoint to resume from");
    o.config = LoadConfig((dir / "config.yaml").string(), {});
    std::istringstream run(ReadFile(dir / "run.txt"));
    std::string key;
    run >> key >> o.envs >> key >> o.seed;
  } else {
    fs::create_directories(dir);
    WriteFileAtomic((dir / "config.yaml").string(), ToYaml(o.config));
    WriteFileAtomic((dir / "run.txt").string(),
                    "envs " + std::to_string(o.envs) + "\nseed " + std::to_string(o.seed) + "\n");
  }
  if (o.steps > 0) o.config.learner.total_steps = o.steps;
  const Config& config = o.config;
  const LearnerConfig& lc = config.learner;
  VecEnv env(config, o.envs, o.threads > 0 ? o.threads : HardwareThreads(), o.seed);
  PpoTrainer trainer(lc, env.obs_dim(), env.num_actions(), o.seed);
  std::string metrics = kMetricsHeader;
  int update = 0;
  if (o.resume) {
    trainer.Load(ckpt.string(), &env);
    update = static_cast<int>(trainer.timesteps() / (long(lc.n_steps) * o.envs));
    if (fs::exists(dir / "metrics.csv"))
      metrics = TrimMetrics(ReadFile(dir / "metrics.csv"), update);
    if (o.progress) {
      std::fprintf(stderr, "resumed %s at %ld steps (update %d)\n", dir.c_str(),
                   trainer.timesteps(), update);
    }
  } else {
    env.Reset();
  }

  std::deque<EpisodeStats> recent;  // the last 100 episodes, for the metrics
  const long per_update = long(lc.n_steps) * o.envs;
  const int total_updates = static_cast<int>((lc.total_steps + per_update - 1) / per_update);
  const double loop_start = Now();
  const long steps_at_start = trainer.timesteps();
  while (update < total_updates) {
    UpdateMetrics m = trainer.Iterate(&env);
    update = m.update;
    result.collect_s += m.collect_s;
    result.update_s += m.update_s;
    for (const EpisodeStats& e : env.TakeFinished()) {
      recent.push_back(e);
      if (recent.size() > 100) recent.pop_front();
    }
    double rew = 0, len = 0, halts = 0, cycle = 0, success = 0;
    for (const EpisodeStats& e : recent) {
      rew += e.episode_return;
      len += e.decisions;
      halts += e.halts;
      cycle += e.sim_s / 60;
      success += e.success;
    }
    const double n = std::max<size_t>(1, recent.size());
    const double sps = per_update / (m.collect_s + m.update_s);
    char row[512];
    std::snprintf(row, sizeof(row),
                  "%d,%ld,%.4f,%.2f,%.3f,%.3f,%.3f,%zu,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.3g,%d,%.3f,"
                  "%.3f,%.1f\n",
                  update, m.timesteps, rew / n, len / n, halts / n, cycle / n, success / n,
                  recent.size(), m.policy_loss, m.value_loss, m.entropy, m.approx_kl,
                  m.clip_fraction, m.explained_variance, m.learning_rate, m.epochs, m.collect_s,
                  m.update_s, sps);
    metrics += row;
    WriteFileAtomic((dir / "metrics.csv").string(), metrics);
    if (update % lc.checkpoint_every == 0 || update == total_updates) {
      trainer.Save(ckpt.string(), env);
    }
    if (o.progress) {
      double rate = (trainer.timesteps() - steps_at_start) / (Now() - loop_start);
      double eta = (long(total_updates) * per_update - trainer.timesteps()) / std::max(rate, 1e-9);
      std::fprintf(stderr,
                   "\r[%d/%d] %ld steps  %.0f steps/s  ETA %s  ep reward %.2f  length %.0f  "
                   "halts %.2f  cycle %.1f min   ",
                   update, total_updates, trainer.timesteps(), rate, Clock(eta).c_str(), rew / n,
                   len / n, halts / n, cycle / n);
    }
  }
  if (o.progress) std::fprintf(stderr, "\n");
  result.timesteps = trainer.timesteps();

  if (o.evaluate) {
    // the trained policy and the baselines on the same seeds, never used in training
    const int episodes = config.eval.episodes;
    const uint64_t seed = config.eval.seed;
    result.evaluation.push_back(
        Evaluate(config, "trained", TrainedPolicyFactory(ckpt.string(), config.eval.sample_actions),
                 episodes, seed, 0));
    for (std::string name : {"greedy", "proactive-rule"}) {
      result.evaluation.push_back(Evaluate(
          config, name, [name] { return MakePolicy(name); }, episodes, seed, 0));
    }
    WriteFileAtomic((dir / "eval.md").string(), MarkdownTable(result.evaluation));
    for (const EvalResult& r : result.evaluation) {
      WriteFileAtomic((dir / ("eval." + r.policy + ".json")).string(), ToJson(r));
    }
  }
  result.wall_s = Now() - start;
  return result;
}

}  // namespace hrc
