#include "hrc/learner/train.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <utility>

#include "hrc/base/byte_io.h"
#include "hrc/base/clock.h"
#include "hrc/base/file_io.h"
#include "hrc/base/formats.h"
#include "hrc/env/vec_env.h"
#include "hrc/eval/metrics.h"
#include "hrc/learner/ppo.h"
#include "hrc/learner/registry.h"

namespace hrc {
namespace {

namespace fs = std::filesystem;

// an episode column of metrics.csv: the mean of a metric of the metric table over the recent
// episodes, under the name the learning curves read
struct EpisodeColumn {
  const char* name;
  const char* metric;  // its key in MetricTable()
  int digits;          // decimals
};
const EpisodeColumn kEpisodeColumns[] = {{"ep_reward_mean", "episode_return", 4},
                                         {"ep_length_mean", "decisions", 2},
                                         {"ep_halts_mean", kHaltsMetric, 3},
                                         {"ep_cycle_time_min_mean", kCycleTimeMetric, 3},
                                         {"ep_success_rate", kSuccessMetric, 3}};
// imitation.csv has the outcome columns only: halts, cycle time, success
constexpr int kFirstOutcomeColumn = 2;

// the header of the columns kEpisodeColumns[first...], each after a comma
std::string EpisodeColumnsHeader(int first) {
  std::string header;
  for (int i = first; i < int(std::size(kEpisodeColumns)); ++i) {
    header += std::string(",") + kEpisodeColumns[i].name;
  }
  return header;
}

// the means of kEpisodeColumns' metrics over `episodes` (0 without episodes)
std::vector<double> EpisodeMeans(const std::vector<EpisodeStats>& episodes) {
  std::vector<double> means;
  for (const EpisodeColumn& c : kEpisodeColumns) {
    means.push_back(SummarizeMetric(MetricByKey(c.metric), episodes).mean);
  }
  return means;
}

// the mean of metric `key` among EpisodeMeans' `means`
double MeanOf(const std::vector<double>& means, const char* key) {
  for (size_t i = 0; i < std::size(kEpisodeColumns); ++i) {
    if (std::strcmp(kEpisodeColumns[i].metric, key) == 0) return means[i];
  }
  throw std::logic_error(std::string("no episode column of metric ") + key);
}

// the values of kEpisodeColumns[first...], each after a comma
std::string EpisodeColumnsRow(const std::vector<double>& means, int first) {
  std::string row;
  for (int i = first; i < int(std::size(kEpisodeColumns)); ++i) {
    char cell[64];
    std::snprintf(cell, sizeof(cell), ",%.*f", kEpisodeColumns[i].digits, means[i]);
    row += cell;
  }
  return row;
}

const std::string& MetricsHeader() {
  static const std::string header = "update,timesteps" + EpisodeColumnsHeader(0) +
                                    ",episodes,policy_loss,value_loss,entropy,approx_kl,"
                                    "clip_fraction,explained_variance,learning_rate,epochs,"
                                    "collect_s,update_s,steps_per_s,comm_s\n";
  return header;
}

// the files a run folder holds (and --force replaces)
bool IsRunFile(const std::string& name) {
  static const char* kFiles[] = {"config.yaml",   "run.yaml",           "run.txt",
                                 "metrics.csv",   "checkpoint.pt",      "eval.md",
                                 "imitation.csv", "learning_curves.png"};
  // a file's temporary forms: being written (.tmp), drawn (.part) or kept while a set of files
  // is replaced (.tmp.old), left by a killed run
  std::string base = name;
  for (const char* suffix : {".old", ".part", ".tmp"}) {
    const size_t n = std::strlen(suffix);
    if (base.size() > n && base.compare(base.size() - n, n, suffix) == 0) {
      base.resize(base.size() - n);
    }
  }
  for (const char* f : kFiles) {
    if (base == f) return true;
  }
  return base.rfind("eval.", 0) == 0 && base.size() > 10 &&
         base.compare(base.size() - 5, 5, ".json") == 0;
}

// whether the run files `names` of a folder hold a run to resume: a checkpoint, or the config and
// run file of a run that stopped before its first checkpoint (it starts again from them)
bool Resumable(const std::vector<std::string>& names) {
  auto has = [&](const char* f) { return std::find(names.begin(), names.end(), f) != names.end(); };
  return has("checkpoint.pt") || (has("config.yaml") && has("run.yaml"));
}

// what a checkpoint stores of the run beside the learner: everything a resume needs to continue
// exactly as the uninterrupted run would have
struct RunState {
  std::string config_yaml;  // the whole config, including the step budget
  int envs = 0;
  uint64_t seed = 0;
  std::string metrics;               // metrics.csv up to the checkpoint
  std::vector<EpisodeStats> window;  // the last 100 episodes behind the metrics
  int world = 1;                     // ranks of a data-parallel run (envs each)
};

std::string ToBytes(const RunState& r) {
  // the tag, and the field-list version before the episode window (hrc/base/formats.h)
  ByteWriter w;
  PutFormatTag(formats::kRunState, &w);
  w.PutVector(std::vector<char>(r.config_yaml.begin(), r.config_yaml.end()));
  w.Put<int64_t>(r.envs);
  w.Put(r.seed);
  w.PutVector(std::vector<char>(r.metrics.begin(), r.metrics.end()));
  PutFormatVersion(formats::kRunState, &w);
  FieldWriter(&w, formats::kRunState.version)(r.window);
  w.Put<int64_t>(r.world);
  return w.bytes();
}

RunState RunStateFromBytes(const std::string& path, const std::string& bytes) {
  ByteReader in(bytes, path + ": run state");
  if (bytes.empty()) {
    throw CheckpointError(path +
                          ": holds no run state (saved outside hrc_train); it can be "
                          "evaluated but not resumed");
  }
  const int legacy = GetFormatTag(formats::kRunState, &in);  // -1: today's tag
  RunState r;
  std::vector<char> text = in.GetVector<char>();
  r.config_yaml.assign(text.begin(), text.end());
  r.envs = static_cast<int>(in.Get<int64_t>());
  r.seed = in.Get<uint64_t>();
  text = in.GetVector<char>();
  r.metrics.assign(text.begin(), text.end());
  if (legacy < 0) {
    FieldReader(&in, GetFormatVersion(formats::kRunState, &in))(r.window);
  } else {
    r.window = ReadEpisodeWindowRaw(&in);  // tags v1 and v2 (formats.h)
  }
  if (legacy != formats::kRunStateV1) r.world = static_cast<int>(in.Get<int64_t>());
  if (!in.done()) in.Fail();
  return r;
}

// a config without its step budget (the one key a resume may change), for comparisons
std::string BudgetFree(Config c) {
  c.learner.total_steps = 0;
  return ToYaml(c);
}

// the first key whose value differs between `a` and `b` (other than `ignore`), or null
std::optional<std::pair<ConfigKeyInfo, ConfigKeyInfo>> DifferingKey(const Config& a,
                                                                    const Config& b,
                                                                    const std::string& ignore) {
  std::vector<ConfigKeyInfo> x = DescribeConfig(a), y = DescribeConfig(b);
  for (size_t k = 0; k < x.size(); ++k) {
    if (x[k].value != y[k].value && x[k].key != ignore) return std::make_pair(x[k], y[k]);
  }
  return std::nullopt;
}

// refuses a config file edited since the checkpoint, naming the first key that differs
void CheckSameConfig(const std::string& file, const Config& on_disk, const Config& trained) {
  if (BudgetFree(on_disk) == BudgetFree(trained)) return;
  if (auto d = DifferingKey(on_disk, trained, "learner.total_steps")) {
    throw RunFolderError(file + ": key '" + d->first.key + "' is " + d->first.value +
                         " but the checkpoint was trained with " + d->second.value +
                         "; a run resumes with the config it started with (start a new run "
                         "to change it)");
  }
}

// data-parallel: rank 0's episodes and every other rank's, in rank order (other ranks: none)
std::vector<EpisodeStats> GatherEpisodes(Collective* group, std::vector<EpisodeStats> mine) {
  if (!group) return mine;
  ByteWriter w;
  w.PutVector(mine);
  std::vector<EpisodeStats> all;
  for (const std::string& bytes : group->Gather(w.bytes())) {
    ByteReader in(bytes, "a rank's episodes");
    for (const EpisodeStats& e : in.GetVector<EpisodeStats>()) all.push_back(e);
  }
  return all;
}

// data-parallel: throws DistributedError unless every rank's parameters hash alike
void CheckParametersAgree(Collective* group, uint64_t hash, int update) {
  const int W = group->world_size();
  std::vector<double> slots(2 * W, 0.0);  // each rank's hash as two exact 32-bit halves
  slots[2 * group->rank()] = static_cast<double>(hash >> 32);
  slots[2 * group->rank() + 1] = static_cast<double>(hash & 0xffffffffULL);
  group->AllReduceSum(slots.data(), slots.size());
  std::string differ;
  for (int r = 1; r < W; ++r) {
    if (slots[2 * r] != slots[0] || slots[2 * r + 1] != slots[1]) {
      differ += (differ.empty() ? "rank " : ", rank ") + std::to_string(r);
    }
  }
  if (!differ.empty()) {
    throw DistributedError("distributed: rank " + std::to_string(group->rank()) +
                           ": the parameters of " + differ + " differ from rank 0's after update " +
                           std::to_string(update) +
                           " (ranks built or configured differently?); the run stops");
  }
}

std::string RunYaml(int envs, uint64_t seed, int world) {
  std::string yaml = "# the run's environment copies and seed (the config is config.yaml)\nenvs: " +
                     std::to_string(envs) + "\nseed: " + std::to_string(seed) + "\n";
  if (world > 1) yaml += "ranks: " + std::to_string(world) + "  # data-parallel, envs each\n";
  return yaml;
}

// the files of folder `dir` (none if it is missing), the run files first (`run_files`), sorted
void FilesIn(const fs::path& dir, std::vector<std::string>* run_files,
             std::vector<std::string>* other_files) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name == ".lock") continue;
    (IsRunFile(name) ? run_files : other_files)->push_back(name);
  }
  std::sort(run_files->begin(), run_files->end());
  std::sort(other_files->begin(), other_files->end());
}

// `names` as a short list for a message
std::string List(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < 4; ++i) s += (i ? ", " : "") + names[i];
  return s + (names.size() > 4 ? ", ..." : "");
}

// prepares a new run folder: refuses one that holds another run unless `force`, and refuses a
// folder that is not a run folder at all
void PrepareNewRunFolder(const fs::path& dir, bool force) {
  std::vector<std::string> run_files, other_files;
  FilesIn(dir, &run_files, &other_files);
  if (!other_files.empty()) {
    throw RunFolderError("--out " + dir.string() + ": exists and is not a run folder (holds " +
                         List(other_files) + "); choose a new or empty folder");
  }
  if (run_files.empty()) return;
  if (!force && Resumable(run_files)) {
    throw RunFolderError("--out " + dir.string() + ": holds a run already (" + List(run_files) +
                         "); continue it with --resume " + dir.string() +
                         ", or replace it with --force");
  }
  if (!force) {
    throw RunFolderError("--out " + dir.string() + ": holds the files of a run that cannot be " +
                         "resumed (" + List(run_files) +
                         ": no checkpoint.pt, nor config.yaml with run.yaml); replace them with "
                         "--force");
  }
  for (const std::string& name : run_files) fs::remove(dir / name);
}

// refuses a PPO budget below one update (it would run a whole update while the run stores the
// smaller budget); 0 is an imitation-only run
void CheckStepBudget(long total_steps, int n_steps, int envs, int world) {
  const long per_update = long(n_steps) * envs * world;
  if (total_steps > 0 && total_steps < per_update) {
    throw ConfigError("--steps " + std::to_string(total_steps) +
                      " (learner.total_steps): below one PPO update of " +
                      std::to_string(per_update) + " steps (learner.n_steps " +
                      std::to_string(n_steps) + " x " + std::to_string(envs) + " environments" +
                      (world > 1 ? " x " + std::to_string(world) + " ranks" : "") +
                      "); give at least " + std::to_string(per_update) +
                      " (or 0 with imitation rounds: imitation only)");
  }
}

std::string Clock(double s) {
  char buf[32];
  int t = static_cast<int>(s);
  std::snprintf(buf, sizeof(buf), "%d:%02d", t / 60, t % 60);
  return buf;
}

// where a run lives and who writes it: rank 0 (the leader) alone touches the folder
struct RunFolder {
  fs::path dir, ckpt;
  int rank = 0, world = 1;
  bool leader() const { return rank == 0; }
};

// parses a run file as RunYaml writes it into `run` (envs, seed, world); false if it is none
bool ParseRunYaml(const std::string& yaml, RunState* run) {
  std::istringstream in(yaml);
  long long envs = 0, world = 1;
  unsigned long long seed = 0;
  bool has_seed = false;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (std::sscanf(line.c_str(), "envs: %lld", &envs) == 1) continue;
    if (std::sscanf(line.c_str(), "seed: %llu", &seed) == 1) {
      has_seed = true;
      continue;
    }
    if (std::sscanf(line.c_str(), "ranks: %lld", &world) == 1) continue;
    return false;
  }
  if (!has_seed || envs < 1 || envs > 4096 || world < 1 || world > 4096) return false;
  run->envs = static_cast<int>(envs);
  run->seed = seed;
  run->world = static_cast<int>(world);
  return yaml == RunYaml(run->envs, run->seed, run->world);
}

// on the leader: checks the run folder of a resumed run (its checkpoint, config and run file, the
// world size) and locks it; returns the run as the checkpoint recorded it (without a checkpoint:
// as config.yaml and run.yaml record its start, without metrics), with --steps applied
RunState CheckResumedFolder(const RunFolder& f, long steps, TrainResult* result) {
  // a resumed run keeps the config, environments and seed it was started with; a run that
  // stopped before its first checkpoint (a full disk, a kill) starts again from them
  const std::string config_file = (f.dir / "config.yaml").string();
  const std::string run_file = (f.dir / "run.yaml").string();
  const bool checkpoint = KindOfPath(f.ckpt.string()) != PathKind::kMissing;
  if (!checkpoint && (KindOfPath(config_file) == PathKind::kMissing ||
                      KindOfPath(run_file) == PathKind::kMissing)) {
    std::vector<std::string> run_files, other_files;
    FilesIn(f.dir, &run_files, &other_files);
    throw CheckpointError(
        "--resume " + f.dir.string() +
        ": no run to resume (no checkpoint.pt, nor the config.yaml and run.yaml of a run that "
        "stopped before its first checkpoint); " +
        (run_files.empty() ? "start one with --out " + f.dir.string()
                           : "it holds " + List(run_files) + ": start the run anew with --out " +
                                 f.dir.string() + " --force"));
  }
  result->lock =
      std::make_shared<FileLock>((f.dir / ".lock").string(), "run folder " + f.dir.string());
  Config trained;
  RunState run;
  if (checkpoint) {
    run = RunStateFromBytes(f.ckpt.string(), ReadCheckpointRunState(f.ckpt.string()));
    ApplyYaml(run.config_yaml, f.ckpt.string() + " (its config)", &trained);
    CheckSameConfig(config_file, LoadConfig(config_file, {}), trained);
  }
  std::string run_yaml;
  try {
    run_yaml = ReadFile(run_file, "run file");
  } catch (const IoError& e) {
    throw RunFolderError(e.what());  // a run folder without its run file is bad input
  }
  if (!checkpoint) {
    // no metrics: the run starts from its first update (Train tells it by them)
    trained = LoadConfig(config_file, {});
    if (!ParseRunYaml(run_yaml, &run)) {
      throw RunFolderError(run_file + ": not a run file of hrc_train (envs, seed, ranks); start " +
                           "the run anew with --out " + f.dir.string() + " --force");
    }
  }
  if (checkpoint && run_yaml != RunYaml(run.envs, run.seed, run.world)) {
    throw RunFolderError((f.dir / "run.yaml").string() + ": differs from the checkpoint's envs " +
                         std::to_string(run.envs) + ", seed " + std::to_string(run.seed) +
                         "; a run resumes as it started");
  }
  if (run.world != f.world) {
    throw RunFolderError((checkpoint ? f.ckpt.string() : run_file) + ": the run was trained on " +
                         std::to_string(run.world) + " rank(s) of " + std::to_string(run.envs) +
                         " environments and resumes only on " + std::to_string(run.world) +
                         " (this launch has " + std::to_string(f.world) +
                         "); start it with WORLD_SIZE=" + std::to_string(run.world) +
                         " (torchrun: --nnodes x --nproc_per_node)");
  }
  if (steps > 0) trained.learner.total_steps = steps;
  CheckStepBudget(trained.learner.total_steps, trained.learner.n_steps, run.envs, run.world);
  run.config_yaml = ToYaml(trained);
  if (!checkpoint) {
    std::fprintf(stderr,
                 "note: %s holds no checkpoint (the run stopped before its first one); it "
                 "starts again from its config.yaml and run.yaml\n",
                 f.dir.c_str());
  }
  return run;
}

// on every rank of a new run, before its folder is made: refuses what the config and the launch
// decide (the step budget, the minibatch split, the cell, stopping table and trace)
void CheckNewRun(const TrainOptions& o, int world) {
  const LearnerConfig& lc = o.config.learner;
  CheckStepBudget(lc.total_steps, lc.n_steps, o.envs, world);
  if (world > 1 && lc.batch_size % world != 0) {
    throw ConfigError("config: key 'learner.batch_size' (" + std::to_string(lc.batch_size) +
                      ") must be a multiple of the world size " + std::to_string(world) +
                      " (each rank takes an equal share of every minibatch)");
  }
  CheckEnvironment(o.config);
}

// on the leader: creates (or, with `force`, takes over) the folder of a new run and locks it;
// returns the run `o` starts
RunState PrepareNewFolder(const RunFolder& f, const TrainOptions& o, TrainResult* result) {
  std::error_code ec;
  fs::create_directories(f.dir, ec);
  if (ec || !fs::is_directory(f.dir)) {
    throw IoError("--out " + f.dir.string() + ": cannot create the run folder (" +
                  (ec ? ec.message() : "not a directory") + ")");
  }
  result->lock =
      std::make_shared<FileLock>((f.dir / ".lock").string(), "run folder " + f.dir.string());
  PrepareNewRunFolder(f.dir, o.force);
  RunState run;
  run.config_yaml = ToYaml(o.config);
  run.envs = o.envs;
  run.seed = o.seed;
  run.world = f.world;
  return run;
}

// data-parallel, a new run: every rank must run the leader's run (the same command line on every
// machine); throws DistributedError naming the first difference
void CheckSameRunAsLeader(const TrainOptions& o, const RunState& leaders, int rank) {
  Config config;
  ApplyYaml(leaders.config_yaml, "rank 0's config", &config);
  std::string what;
  if (auto d = DifferingKey(o.config, config, "")) {
    what = "key '" + d->first.key + "' is " + d->first.value + " here but " + d->second.value +
           " on rank 0";
  } else if (leaders.envs != o.envs || leaders.seed != o.seed) {
    what = "--envs/--seed " + std::to_string(o.envs) + "/" + std::to_string(o.seed) + " here but " +
           std::to_string(leaders.envs) + "/" + std::to_string(leaders.seed) + " on rank 0";
  }
  if (!what.empty()) {
    throw DistributedError("distributed: rank " + std::to_string(rank) + ": " + what +
                           "; start every rank with the same options");
  }
}

// the metrics a resumed run had written, upgraded to this build's columns
std::string ResumedMetrics(const std::string& metrics) {
  if (metrics.compare(0, MetricsHeader().size(), MetricsHeader()) == 0) return metrics;
  // a run from before the comm_s column: the column added, 0 in its rows
  std::istringstream in(metrics);
  std::string line, upgraded = MetricsHeader();
  std::getline(in, line);
  while (std::getline(in, line)) upgraded += line + ",0\n";
  return upgraded;
}

// resumes `trainer` and `env` from the checkpoint; returns the number of updates done. Refuses a
// budget below the steps made and a complete run; notes a metrics.csv that disagreed
int ResumeTrainer(const RunFolder& f, const TrainOptions& o, const std::string& metrics,
                  int total_updates, long per_update, PpoTrainer* trainer, VecEnv* env) {
  trainer->Load(f.ckpt.string(), env);
  const int update = static_cast<int>(trainer->timesteps() / per_update);
  if (long(total_updates) * per_update < trainer->timesteps()) {
    throw RunFolderError("--steps " + std::to_string(o.config.learner.total_steps) +
                         ": below the " + std::to_string(trainer->timesteps()) +
                         " steps the run in " + f.dir.string() + " has made");
  }
  if (f.leader() && update == total_updates && fs::exists(f.dir / "eval.md")) {
    throw RunFolderError(f.dir.string() + ": the run is complete (" +
                         std::to_string(trainer->timesteps()) +
                         " steps); extend it with --resume " + f.dir.string() + " --steps S, S > " +
                         std::to_string(trainer->timesteps()));
  }
  // metrics.csv is rewritten from the checkpoint's copy; say so if the file disagreed
  std::string on_disk;
  if (f.leader() && fs::exists(f.dir / "metrics.csv")) {
    on_disk = ReadFile((f.dir / "metrics.csv").string());
  }
  if (f.leader() && on_disk.compare(0, metrics.size(), metrics) != 0) {
    std::fprintf(stderr,
                 "note: %s/metrics.csv differs from the checkpoint's record of it; rewritten "
                 "from the checkpoint\n",
                 f.dir.c_str());
  }
  if (o.progress && f.leader()) {
    std::fprintf(stderr, "resumed %s at %ld steps (update %d)\n", f.dir.c_str(),
                 trainer->timesteps(), update);
  }
  return update;
}

// imitation (DAgger) before PPO: the teacher labels, the student learns, one row of
// imitation.csv per round; returns the seconds it took
double RunImitation(const RunFolder& f, const TrainOptions& o, Collective* group,
                    PpoTrainer* trainer, VecEnv* env) {
  const LearnerConfig& lc = o.config.learner;
  if (!o.teacher)
    throw std::invalid_argument("Train: learner.imitation_rounds > 0 needs a teacher");
  const double t0 = MonotonicSeconds();
  env->SetTeacher(o.teacher);
  std::string csv = "round,samples,agreement,fitted_agreement,policy_loss,value_loss,episodes" +
                    EpisodeColumnsHeader(kFirstOutcomeColumn) + ",collect_s,fit_s\n";
  for (int round = 0; round < lc.imitation_rounds; ++round) {
    ImitationMetrics im = trainer->Imitate(env);
    const std::vector<EpisodeStats> ended = GatherEpisodes(group, env->TakeFinished());
    const std::vector<double> means = EpisodeMeans(ended);
    char head[160], tail[64];
    std::snprintf(head, sizeof(head), "%d,%ld,%.4f,%.4f,%.5f,%.5f,%zu", im.round, im.samples,
                  im.agreement, im.fitted_agreement, im.policy_loss, im.value_loss, ended.size());
    std::snprintf(tail, sizeof(tail), ",%.2f,%.2f\n", im.collect_s, im.fit_s);
    csv += head + EpisodeColumnsRow(means, kFirstOutcomeColumn) + tail;
    if (f.leader()) WriteFileAtomic((f.dir / "imitation.csv").string(), csv);
    if (o.progress && f.leader()) {
      std::fprintf(stderr,
                   "\rimitation round %d/%d: %ld labels, agreement %.3f (fitted %.3f), "
                   "episodes %zu: halts %.2f cycle %.1f min   ",
                   round + 1, lc.imitation_rounds, im.samples, im.agreement, im.fitted_agreement,
                   ended.size(), MeanOf(means, kHaltsMetric), MeanOf(means, kCycleTimeMetric));
    }
  }
  if (o.progress && f.leader()) std::fprintf(stderr, "\n");
  env->SetTeacher({});
  trainer->EndImitation();
  return MonotonicSeconds() - t0;
}

// one row of metrics.csv: the update, the means over the recent episodes, the update's losses and
// times; `comm` the seconds it spent in collectives
std::string MetricsRow(const UpdateMetrics& m, const std::deque<EpisodeStats>& recent, double sps,
                       double comm) {
  const std::vector<double> means =
      EpisodeMeans(std::vector<EpisodeStats>(recent.begin(), recent.end()));
  char head[64], tail[384];
  std::snprintf(head, sizeof(head), "%d,%ld", m.update, m.timesteps);
  std::snprintf(
      tail, sizeof(tail), ",%zu,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.3g,%d,%.3f,%.3f,%.1f,%.3f\n",
      recent.size(), m.policy_loss, m.value_loss, m.entropy, m.approx_kl, m.clip_fraction,
      m.explained_variance, m.learning_rate, m.epochs, m.collect_s, m.update_s, sps, comm);
  return head + EpisodeColumnsRow(means, 0) + tail;
}

// the trained policy and the baselines on the same seeds, never used in training, written into
// the run folder
std::vector<EvalResult> EvaluateRun(const RunFolder& f, const Config& config) {
  const int episodes = config.eval.episodes;
  const uint64_t seed = config.eval.seed;
  std::vector<EvalResult> out;
  out.push_back(
      Evaluate(config, "trained", ResolvePolicy(f.ckpt.string(), config), episodes, seed, 0));
  for (std::string name : {"greedy", "proactive-rule"}) {
    out.push_back(Evaluate(config, name, ResolvePolicy(name, config), episodes, seed, 0));
  }
  // eval.md marks a complete run: it never stands without the JSON files beside it
  OutputSet files;
  files.Write((f.dir / "eval.md").string(), MarkdownTable(out));
  for (const EvalResult& r : out) {
    files.Write((f.dir / ("eval." + r.policy + ".json")).string(), ToJson(r));
  }
  files.Commit();
  return out;
}

}  // namespace

TrainResult Train(const TrainOptions& options) {
  const double start = MonotonicSeconds();
  TrainResult result;
  TrainOptions o = options;
  Collective* group = o.group;
  RunFolder f;
  f.rank = group ? group->rank() : 0;
  f.world = group ? group->world_size() : 1;
  f.dir = o.out_dir;
  f.ckpt = f.dir / "checkpoint.pt";
  result.rank = f.rank;
  result.world_size = f.world;
  result.run_dir = f.dir.string();
  if (o.steps > 0) o.config.learner.total_steps = o.steps;

  // what the config and the launch decide is refused before the run folder is made
  if (!o.resume) CheckNewRun(o, f.world);
  // the run every rank runs: prepared (or checked, resumed) by the leader, sent to the others
  auto prepare = [&] {
    return ToBytes(o.resume ? CheckResumedFolder(f, o.steps, &result)
                            : PrepareNewFolder(f, o, &result));
  };
  const RunState leaders =
      RunStateFromBytes(f.ckpt.string(), group ? FromRankZero(*group, prepare) : prepare());
  if (!o.resume && !f.leader()) CheckSameRunAsLeader(o, leaders, f.rank);
  // a resumed run that stopped before its first checkpoint (its run state has no metrics) starts
  // again from its first update, as it started
  const bool from_start = o.resume && leaders.metrics.empty();
  std::string metrics = MetricsHeader();
  std::deque<EpisodeStats> recent;  // the last 100 episodes, for the metrics
  if (o.resume) {
    Config trained;
    ApplyYaml(leaders.config_yaml, f.ckpt.string() + " (its config)", &trained);
    o.config = trained;
    o.envs = leaders.envs;
    o.seed = leaders.seed;
    if (!from_start) metrics = ResumedMetrics(leaders.metrics);
    recent.assign(leaders.window.begin(), leaders.window.end());
  }
  if (from_start && o.config.learner.imitation_rounds > 0 && !o.teacher) {
    try {
      o.teacher = ResolvePolicy(o.config.learner.imitation_teacher, o.config,
                                "config: key 'learner.imitation_teacher':");
    } catch (const PolicyNameError& e) {
      throw ConfigError(e.what());
    }
  }
  const Config& config = o.config;
  const LearnerConfig& lc = config.learner;

  // data-parallel: this rank's slice of the pool of all ranks' environments
  VecEnv env(config, o.envs, o.threads > 0 ? o.threads : HardwareThreads(), o.seed, f.rank * o.envs,
             f.world * o.envs);
  // an asymmetric critic reads the oracle fields after the observation
  env.SetOracleFields(lc.critic_input == CriticInput::kOracle);
  PpoTrainer trainer(
      lc, ObsDim(env.cell(), config.perception.mode), env.num_actions(), o.seed,
      ObservationLayoutName(config.perception.mode, config.perception.intent_leave_model), group,
      f.rank * o.envs);
  trainer.SetCell(env.cell().name(), env.cell().digest());
  const long per_update = long(lc.n_steps) * o.envs * f.world;
  const int total_updates = static_cast<int>((lc.total_steps + per_update - 1) / per_update);
  int update = 0;
  if (o.resume && !from_start) {
    update = ResumeTrainer(f, o, metrics, total_updates, per_update, &trainer, &env);
  } else {
    env.Reset();
  }
  // the whole run configuration, including the step budget, as resume will use it: the three
  // files are replaced together, so that a run folder never holds a config of one run and the
  // run file of another
  if (f.leader()) {
    OutputSet start;
    start.Write((f.dir / "config.yaml").string(), ToYaml(config));
    start.Write((f.dir / "run.yaml").string(), RunYaml(o.envs, o.seed, f.world));
    start.Write((f.dir / "metrics.csv").string(), metrics);
    start.Commit();
  }
  RunState run;
  run.envs = o.envs;
  run.seed = o.seed;
  run.world = f.world;
  run.config_yaml = ToYaml(config);

  // the curriculum from oracle to tracked fields: the share of truth episodes at `steps` PPO steps
  auto truth_share = [&](long steps) {
    if (lc.intent_curriculum_steps <= 0) return 0.0;
    return std::max(0.0, 1.0 - double(steps) / double(lc.intent_curriculum_steps));
  };
  if ((!o.resume || from_start) && lc.imitation_rounds > 0) {
    env.SetTruthShare(truth_share(0));
    result.imitation_s = RunImitation(f, o, group, &trainer, &env);
    // the imitated policy is a checkpoint of its own: a run may stop here (total_steps 0)
    run.metrics = metrics;
    trainer.Save(f.ckpt.string(), &env, ToBytes(run));
  }

  // PPO, one metrics row per update
  const double loop_start = MonotonicSeconds();
  double comm_before = group ? group->comm_s() : 0;
  const long steps_at_start = trainer.timesteps();
  while (update < total_updates) {
    env.SetTruthShare(truth_share(trainer.timesteps()));
    UpdateMetrics m = trainer.Iterate(&env);
    update = m.update;
    result.collect_s += m.collect_s;
    result.update_s += m.update_s;
    for (const EpisodeStats& e : GatherEpisodes(group, env.TakeFinished())) {
      recent.push_back(e);
      if (recent.size() > 100) recent.pop_front();
    }
    // seconds this update spent in collectives (rank 0's; 0 for one process)
    const double comm = group ? group->comm_s() - comm_before : 0;
    comm_before += comm;
    metrics += MetricsRow(m, recent, per_update / (m.collect_s + m.update_s), comm);
    if (f.leader()) WriteFileAtomic((f.dir / "metrics.csv").string(), metrics);
    if (group && update % config.distributed.check_every == 0) {
      CheckParametersAgree(group, trainer.ParameterHash(), update);
    }
    if (update % lc.checkpoint_every == 0 || update == total_updates) {
      run.metrics = metrics;
      run.window.assign(recent.begin(), recent.end());
      trainer.Save(f.ckpt.string(), &env, ToBytes(run));
    }
    if (o.progress && f.leader()) {
      const std::vector<double> means =
          EpisodeMeans(std::vector<EpisodeStats>(recent.begin(), recent.end()));
      double rate = (trainer.timesteps() - steps_at_start) / (MonotonicSeconds() - loop_start);
      double eta = (long(total_updates) * per_update - trainer.timesteps()) / std::max(rate, 1e-9);
      std::fprintf(stderr,
                   "\r[%d/%d] %ld steps  %.0f steps/s  ETA %s  ep reward %.2f  length %.0f  "
                   "halts %.2f  cycle %.1f min   ",
                   update, total_updates, trainer.timesteps(), rate, Clock(eta).c_str(),
                   MeanOf(means, "episode_return"), MeanOf(means, "decisions"),
                   MeanOf(means, kHaltsMetric), MeanOf(means, kCycleTimeMetric));
    }
  }
  if (o.progress && f.leader()) std::fprintf(stderr, "\n");
  result.timesteps = trainer.timesteps();
  if (group) result.comm_s = group->comm_s();

  if (o.evaluate && f.leader()) result.evaluation = EvaluateRun(f, config);
  result.wall_s = MonotonicSeconds() - start;
  return result;
}

}  // namespace hrc
