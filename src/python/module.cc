// hrc_twin._core: the twin's environment, vectorized environment, policies and network export
// as a Python extension (pybind11). The package hrc_twin (python/hrc_twin) wraps it in
// Gymnasium's interfaces; docs/python.md documents both. Thread-safety: every object here is
// used from one Python thread at a time (the GIL); the GIL is released while the C++ side steps.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/clock.h"
#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/base/rng.h"
#include "hrc/base/thread_pool.h"
#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/env/observation.h"
#include "hrc/env/policy.h"
#include "hrc/env/vec_env.h"
#include "hrc/eval/eval.h"
#include "hrc/eval/metrics.h"
#include "hrc/learner/ppo.h"
#include "hrc/learner/registry.h"
#include "hrc/render/episode_video.h"
#include "hrc/render/renderer.h"
#include "hrc/render/scene.h"
#include "hrc/twin/cell_model.h"

namespace py = pybind11;

namespace hrc_python {
namespace {

// a copy of `n` values at `data` as a new NumPy array
template <typename T>
py::array_t<T> Copy(const T* data, size_t n) {
  py::array_t<T> out(static_cast<py::ssize_t>(n));
  std::copy(data, data + n, out.mutable_data());
  return out;
}

py::array_t<float> ObsArray(const hrc::Observation& obs) { return Copy(obs.data(), obs.size()); }

py::array_t<bool> MaskArray(const hrc::ActionMask& mask, int n) {
  return Copy(mask.data(), static_cast<size_t>(n));
}

// the per-episode columns of hrc_eval --csv (the metric table's kEpisodeCsvView) of `e`, under
// the same names, plus Gymnasium's RecordEpisodeStatistics keys: r (return) and l (decisions)
py::dict EpisodeDict(const hrc::EpisodeStats& e, uint64_t seed) {
  py::dict d;
  d["seed"] = seed;
  for (const hrc::EpisodeMetric* m : hrc::MetricsIn(hrc::kEpisodeCsvView)) {
    const double v = m->value(e);
    if (m->count) {
      d[m->episode_column] = static_cast<long long>(v);
    } else {
      d[m->episode_column] = v;
    }
  }
  d["r"] = e.episode_return;
  d["l"] = e.decisions;
  return d;
}

// the episode columns' names, in hrc_eval --csv order (after policy, physics, seed)
std::vector<std::string> EpisodeColumns() {
  std::vector<std::string> names;
  for (const hrc::EpisodeMetric* m : hrc::MetricsIn(hrc::kEpisodeCsvView)) {
    names.push_back(m->episode_column);
  }
  return names;
}

py::list ObservationTableList(const hrc::Cell& cell, hrc::PerceptionMode mode) {
  py::list rows;
  int offset = 0;
  for (const hrc::ObsField& f : hrc::ObservationTable(cell, mode)) {
    py::dict row;
    row["group"] = f.group;
    row["name"] = f.name;
    row["offset"] = offset;
    row["size"] = f.size;
    row["lo"] = f.lo;
    row["hi"] = f.hi;
    row["clipped"] = f.clipped;
    row["doc"] = f.doc;
    rows.append(row);
    offset += f.size;
  }
  return rows;
}

std::vector<std::string> ActionNames(const hrc::Cell& cell) {
  std::vector<std::string> names;
  for (int a = 0; a < cell.num_actions(); ++a) names.push_back(cell.ActionName(a));
  return names;
}

// an environment's state as Python holds it: the C++ state and its episode's seed (which the
// statistics report); its bytes are the seed (8 bytes, little-endian) and the state's bytes
struct PyEnvState {
  hrc::EnvState state;
  uint64_t seed = 0;
};

std::string StateBytes(const PyEnvState& s) {
  std::string out(8, '\0');
  for (int k = 0; k < 8; ++k) out[k] = static_cast<char>((s.seed >> (8 * k)) & 0xff);
  return out + hrc::EnvStateToBytes(s.state);
}

// one environment with its own cell model, planner and (on the first render) renderer
class PyEnv {
 public:
  explicit PyEnv(const hrc::Config& config) : config_(config) {
    hrc::CheckEnvironment(config);
    cell_ = hrc::CellModel::ForConfig(config.env);
    planner_ = std::make_shared<const hrc::Planner>(cell_, config.robot);
    env_ = std::make_unique<hrc::Env>(cell_, planner_, config);
  }

  py::tuple Reset(uint64_t seed) {
    hrc::ResetResult r;
    {
      py::gil_scoped_release release;
      r = env_->Reset(seed);
    }
    started_ = true;
    seed_ = seed;
    return py::make_tuple(ObsArray(r.obs), MaskArray(r.action_mask, num_actions()));
  }

  // (obs, mask, reward, terminated, truncated, info)
  py::tuple Step(int action) {
    if (!started_) throw std::logic_error("step() before reset(): call reset() first");
    if (env_->done()) {
      throw std::logic_error("step() after the episode ended: call reset() first");
    }
    CheckAction(action);
    hrc::StepResult r;
    {
      py::gil_scoped_release release;
      r = env_->Step(action);
    }
    py::array_t<bool> mask = MaskArray(r.action_mask, num_actions());
    py::dict info = StepInfo(r.info);
    info["action_mask"] = mask;
    if (r.terminated || r.truncated) info["episode"] = EpisodeDict(env_->stats(), seed_);
    return py::make_tuple(ObsArray(r.obs), mask, r.reward, r.terminated, r.truncated, info);
  }

  py::dict StepInfo(const hrc::StepInfo& s) const {
    const hrc::Twin& twin = env_->twin();
    py::dict info;
    info["halt"] = s.halts > 0;
    info["halts"] = s.halts;
    info["halted_s"] = s.halted_s;
    info["slowed_s"] = s.slowed_s;
    info["proximity_s"] = s.proximity_s;
    info["speed_override"] = twin.speed_override();
    info["separation_m"] = twin.separation();
    info["sim_time_s"] = twin.time();
    info["duration_s"] = s.duration_s;
    info["success"] = s.success;
    info["physics_fault"] = s.physics_fault;
    info["redundant_tool_change"] = s.redundant_tool_change;
    info["needless_wait"] = s.needless_wait;
    return info;
  }

  void CheckAction(int action) const {
    const int n = num_actions();
    if (action < 0 || action >= n) {
      throw std::invalid_argument("action " + std::to_string(action) + " outside [0, " +
                                  std::to_string(n - 1) + "]");
    }
    if (!env_->action_mask()[action]) {
      throw std::invalid_argument("action " + std::to_string(action) + " (" +
                                  env_->cell().ActionName(action) +
                                  ") is not valid now (see action_masks())");
    }
  }

  py::array_t<float> Observe() const {
    RequireStarted("observe");
    return ObsArray(env_->Observe());
  }
  py::array_t<bool> Mask() const {
    RequireStarted("action_masks");
    return MaskArray(env_->action_mask(), num_actions());
  }
  py::dict Episode() const {
    RequireStarted("episode");
    return EpisodeDict(env_->stats(), seed_);
  }

  PyEnvState Snapshot() const {
    RequireStarted("snapshot");
    return {env_->Snapshot(), seed_};
  }
  // (a state of another model is refused by the twin's physics restore)
  void Restore(const PyEnvState& state) {
    env_->Restore(state.state);
    started_ = true;
    seed_ = state.seed;
  }
  void Fork(const PyEnvState& state, uint64_t human_seed) {
    env_->Fork(state.state, human_seed);
    started_ = true;
    seed_ = state.seed;
  }
  PyEnvState StateFromBytes(const py::bytes& bytes) const {
    const std::string b(bytes);
    if (b.size() < 8) throw std::invalid_argument("environment state bytes: too short (no seed)");
    PyEnvState s;
    for (int k = 0; k < 8; ++k) s.seed |= uint64_t(static_cast<unsigned char>(b[k])) << (8 * k);
    s.state = hrc::EnvStateFromBytes(cell_->model(), b.substr(8));
    return s;
  }

  // what reads the episode needs one
  void RequireStarted(const char* what) const {
    if (!started_)
      throw std::logic_error(std::string(what) + "() before reset(): call reset() first");
  }

  // an RGB frame (height, width, 3) of the twin now, through OSMesa
  py::array_t<uint8_t> Render(const std::string& label) {
    RequireStarted("render");
    if (!renderer_) {
      scene_ = std::make_unique<hrc::SceneView>(*cell_);
      hrc::RenderOptions o{config_.render.width, config_.render.height, config_.render.camera};
      hrc::ValidateRenderOptions(scene_->model(), o);
      renderer_ = std::make_unique<hrc::Renderer>(scene_->model(), o);
    }
    scene_->Update(env_->twin());
    std::optional<hrc::IntentEstimate> belief;
    if (config_.perception.mode == hrc::PerceptionMode::kTracked) belief = env_->intent_estimate();
    const auto& rgb =
        renderer_->Render(scene_->model(), scene_->data(),
                          hrc::DecorateFrame(env_->twin(), label, belief ? &*belief : nullptr));
    py::array_t<uint8_t> out({renderer_->height(), renderer_->width(), 3});
    std::copy(rgb.begin(), rgb.end(), out.mutable_data());
    return out;
  }

  void Close() {
    renderer_.reset();
    scene_.reset();
  }

  int num_actions() const { return env_->num_actions(); }
  int obs_dim() const { return env_->obs_dim(); }
  const hrc::Env& env() const { return *env_; }
  const hrc::Config& config() const { return config_; }
  bool done() const { return env_->done(); }
  uint64_t seed() const { return seed_; }

 private:
  hrc::Config config_;
  std::shared_ptr<const hrc::CellModel> cell_;
  std::shared_ptr<const hrc::Planner> planner_;
  std::unique_ptr<hrc::Env> env_;
  bool started_ = false;
  uint64_t seed_ = 0;
  // declared after the environment: destroyed first
  std::unique_ptr<hrc::SceneView> scene_;
  std::unique_ptr<hrc::Renderer> renderer_;
};

// N environments stepped by the C++ VecEnv's thread pool; its batch buffers are the arrays
class PyVecEnv {
 public:
  PyVecEnv(const hrc::Config& config, int num_envs, int threads, uint64_t seed)
      : config_(config), seed_(seed) {
    if (num_envs < 1 || num_envs > 4096) {
      throw std::invalid_argument("num_envs " + std::to_string(num_envs) + " outside [1, 4096]");
    }
    if (threads < 0 || threads > 1024) {
      throw std::invalid_argument("threads " + std::to_string(threads) + " outside [0, 1024]");
    }
    hrc::CheckEnvironment(config);
    threads_ = threads > 0 ? threads : hrc::HardwareThreads();
    Make(num_envs);
  }

  void Reset(std::optional<uint64_t> seed) {
    if (seed) {
      seed_ = *seed;
      Make(env_->num_envs());  // the episode counters restart at the seed
    }
    {
      py::gil_scoped_release release;
      env_->Reset();
    }
    started_ = true;
  }

  // steps every environment (all actions checked first); the episodes that ended are then in
  // Finished()
  void Step(py::array_t<int, py::array::c_style | py::array::forcecast> actions) {
    if (!started_) throw std::logic_error("step() before reset(): call reset() first");
    const int n = env_->num_envs(), a_n = env_->num_actions();
    if (actions.ndim() != 1 || actions.shape(0) != n) {
      throw std::invalid_argument("actions: expected shape (" + std::to_string(n) + ",)");
    }
    const int* a = actions.data();
    const uint8_t* mask = env_->action_mask();
    for (int i = 0; i < n; ++i) {
      if (a[i] < 0 || a[i] >= a_n) {
        throw std::invalid_argument("actions[" + std::to_string(i) + "] = " + std::to_string(a[i]) +
                                    " outside [0, " + std::to_string(a_n - 1) + "]");
      }
      if (!mask[size_t(i) * a_n + a[i]]) {
        throw std::invalid_argument("actions[" + std::to_string(i) + "] = " + std::to_string(a[i]) +
                                    " (" + env_->cell().ActionName(a[i]) +
                                    ") is not valid now (see action_masks())");
      }
    }
    {
      py::gil_scoped_release release;
      env_->Step(a);
    }
    // the ended episodes' statistics, in environment order
    std::vector<hrc::EpisodeStats> done = env_->TakeFinished();
    finished_.clear();
    size_t k = 0;
    for (int i = 0; i < n; ++i) {
      if (!env_->terminated()[i] && !env_->truncated()[i]) continue;
      if (k >= done.size()) throw std::logic_error("VecEnv: an ended episode without statistics");
      const uint64_t seed = seed_ + i + uint64_t(n) * episodes_[i]++;
      finished_.push_back({i, done[k++], seed});
    }
  }

  // the C++ VecEnv's own rate, for the Python loop's benchmark: `steps` steps with uniformly
  // drawn valid actions chosen in C++ (no Python in the loop); returns the wall seconds
  double BenchRandom(int steps, uint64_t seed) {
    if (!started_) throw std::logic_error("bench_random() before reset(): call reset() first");
    py::gil_scoped_release release;
    hrc::Rng rng;
    rng.Seed(seed);
    const int n = env_->num_envs(), a_n = env_->num_actions();
    std::vector<int> actions(n);
    const double t0 = hrc::MonotonicSeconds();
    for (int t = 0; t < steps; ++t) {
      const uint8_t* mask = env_->action_mask();
      for (int i = 0; i < n; ++i) {
        int valid = 0;
        for (int a = 0; a < a_n; ++a) valid += mask[size_t(i) * a_n + a];
        int pick = static_cast<int>(rng.Uniform() * valid);
        for (int a = 0; a < a_n; ++a) {
          if (mask[size_t(i) * a_n + a] && pick-- == 0) actions[i] = a;
        }
      }
      env_->Step(actions.data());
      for (int i = 0; i < n; ++i) {
        episodes_[i] += env_->terminated()[i] || env_->truncated()[i];
      }
      env_->TakeFinished();
    }
    return hrc::MonotonicSeconds() - t0;
  }

  // (env index, episode dict) of each episode that ended at the last step, in env order
  py::list Finished() const {
    py::list out;
    for (const Ended& e : finished_)
      out.append(py::make_tuple(e.env, EpisodeDict(e.stats, e.seed)));
    return out;
  }

  // a view of `n` values at `data` shaped `shape`, alive as long as this object
  template <typename T>
  py::array View(py::object self, const T* data, std::vector<py::ssize_t> shape,
                 const char* dtype) const {
    py::array a(py::dtype(dtype), shape, {}, data, self);
    return a;
  }

  int num_envs() const { return env_->num_envs(); }
  int obs_dim() const { return env_->obs_dim(); }
  int num_actions() const { return env_->num_actions(); }
  int threads() const { return threads_; }
  uint64_t seed() const { return seed_; }
  const hrc::VecEnv& env() const { return *env_; }
  const hrc::Config& config() const { return config_; }

 private:
  struct Ended {
    int env;
    hrc::EpisodeStats stats;
    uint64_t seed;
  };
  void Make(int num_envs) {
    env_ = std::make_unique<hrc::VecEnv>(config_, num_envs, threads_, seed_);
    episodes_.assign(num_envs, 0);
    started_ = false;
  }

  hrc::Config config_;
  uint64_t seed_;
  int threads_ = 1;
  std::unique_ptr<hrc::VecEnv> env_;
  std::vector<uint64_t> episodes_;  // ended episodes per environment (its next seed)
  std::vector<Ended> finished_;
  bool started_ = false;
};

// a registered policy or a trained run; one instance per environment
class PyPolicy {
 public:
  PyPolicy(const std::string& name, const hrc::Config& config)
      : name_(name), label_(hrc::PolicyLabel(name)) {
    hrc::PolicyFactory make = hrc::ResolvePolicy(name, config, "policy");
    policy_ = make();
    registered_ = hrc::FindRegisteredPolicy(name) != nullptr;
    const auto cell = hrc::Cell::Load(config.env.cell);
    // a learned policy acts from the observation alone
    hrc::Observation probe(hrc::ObsDim(*cell, config.perception.mode));
    hrc::ActionMask none{};
    none[0] = true;
    learned_ = !registered_ && policy_->Evaluate(probe, none).has_value();
    num_actions_ = cell->num_actions();
    cell_ = cell->name();
    mode_ = config.perception.mode;
    obs_dim_ = static_cast<int>(probe.size());
  }

  void Reset(uint64_t seed) { policy_->Reset(seed); }

  int Act(const PyEnv& env) {
    env.RequireStarted("act");
    if (env.done()) throw std::logic_error("act(): the episode has ended");
    // a policy acts on the cell and observation layout it was made for
    if (env.env().cell().name() != cell_ || env.obs_dim() != obs_dim_ ||
        env.config().perception.mode != mode_) {
      throw std::invalid_argument("act(): policy '" + name_ + "' was made for cell '" + cell_ +
                                  "' with observation layout '" + hrc::PerceptionModeName(mode_) +
                                  "' (" + std::to_string(obs_dim_) +
                                  " floats); this environment is cell '" + env.env().cell().name() +
                                  "', layout '" +
                                  hrc::PerceptionModeName(env.config().perception.mode) + "' (" +
                                  std::to_string(env.obs_dim()) +
                                  " floats): load the policy with the environment's config");
    }
    py::gil_scoped_release release;
    return policy_->Act(env.env(), env.env().Observe(), env.env().action_mask());
  }

  // the most likely valid action of each row of obs (n, obs_dim) under mask (n, num_actions)
  py::array_t<int64_t> Predict(py::array_t<float, py::array::c_style | py::array::forcecast> obs,
                               py::array_t<bool, py::array::c_style | py::array::forcecast> mask) {
    RequireLearned("predict");
    if (obs.ndim() != 2 || obs.shape(1) != obs_dim_) {
      throw std::invalid_argument("obs: expected shape (n, " + std::to_string(obs_dim_) + ")");
    }
    const py::ssize_t n = obs.shape(0);
    if (mask.ndim() != 2 || mask.shape(0) != n || mask.shape(1) != num_actions_) {
      throw std::invalid_argument("mask: expected shape (" + std::to_string(n) + ", " +
                                  std::to_string(num_actions_) + ")");
    }
    py::array_t<int64_t> out(n);
    const float* o = obs.data();
    const bool* m = mask.data();
    int64_t* a = out.mutable_data();
    for (py::ssize_t i = 0; i < n; ++i) {
      bool any = false;
      for (int k = 0; k < num_actions_; ++k) any |= m[i * num_actions_ + k];
      if (!any)
        throw std::invalid_argument("mask: row " + std::to_string(i) + " has no valid action");
    }
    {
      py::gil_scoped_release release;
      hrc::Observation row(obs_dim_);
      hrc::ActionMask am{};
      for (py::ssize_t i = 0; i < n; ++i) {
        std::copy(o + i * obs_dim_, o + (i + 1) * obs_dim_, row.begin());
        std::fill(am.begin(), am.end(), false);
        std::copy(m + i * num_actions_, m + (i + 1) * num_actions_, am.begin());
        a[i] = policy_->Evaluate(row, am)->action;
      }
    }
    return out;
  }

  // (action, probabilities, value or None) of one observation
  py::tuple Evaluate(py::array_t<float, py::array::c_style | py::array::forcecast> obs,
                     py::array_t<bool, py::array::c_style | py::array::forcecast> mask) {
    RequireLearned("evaluate");
    if (obs.ndim() != 1 || obs.shape(0) != obs_dim_ || mask.ndim() != 1 ||
        mask.shape(0) != num_actions_) {
      throw std::invalid_argument("evaluate: expected obs (" + std::to_string(obs_dim_) +
                                  ",) and mask (" + std::to_string(num_actions_) + ",)");
    }
    hrc::Observation row(obs.data(), obs.data() + obs_dim_);
    hrc::ActionMask am{};
    std::copy(mask.data(), mask.data() + num_actions_, am.begin());
    if (std::none_of(am.begin(), am.end(), [](bool b) { return b; })) {
      throw std::invalid_argument("mask: no valid action");
    }
    hrc::PolicyOutput p = *policy_->Evaluate(row, am);
    py::object value = p.value ? py::object(py::float_(*p.value)) : py::object(py::none());
    return py::make_tuple(p.action, Copy(p.probabilities.data(), size_t(num_actions_)), value);
  }

  const std::string& name() const { return name_; }
  const std::string& label() const { return label_; }
  bool learned() const { return learned_; }

 private:
  void RequireLearned(const char* what) const {
    if (!learned_) {
      throw std::invalid_argument(std::string(what) + "(): policy '" + name_ +
                                  "' reads the twin, not the observation; use act(env)");
    }
  }
  std::string name_, label_;
  std::string cell_;  // the cell and layout the policy was made for
  hrc::PerceptionMode mode_ = hrc::PerceptionMode::kOracle;
  std::unique_ptr<hrc::Policy> policy_;
  bool registered_ = false, learned_ = false;
  int num_actions_ = 0, obs_dim_ = 0;
};

py::dict HeadDict(const hrc::ExportedHead& h) {
  py::list layers;
  for (const hrc::ExportedLayer& l : h.layers) {
    py::dict d;
    py::array_t<float> w({l.out, l.in});
    std::copy(l.weight.begin(), l.weight.end(), w.mutable_data());
    d["weight"] = w;
    d["bias"] = Copy(l.bias.data(), l.bias.size());
    d["activated"] = l.activated;
    layers.append(d);
  }
  py::dict out;
  out["columns"] = h.columns;
  out["layers"] = layers;
  return out;
}

py::dict ExportNetworkDict(const std::string& path, const hrc::Config& config) {
  hrc::ExportedNetwork n =
      hrc::ExportNetwork(path, config.perception.mode, config.perception.intent_leave_model,
                         hrc::Cell::Load(config.env.cell));
  py::dict d;
  d["obs_dim"] = n.obs_dim;
  d["num_actions"] = n.num_actions;
  d["activation"] = n.activation;
  d["layout"] = n.layout;
  d["cell"] = n.cell;
  d["actor"] = HeadDict(n.actor);
  d["critic"] = n.has_critic ? py::object(HeadDict(n.critic)) : py::object(py::none());
  return d;
}

// what one decision of a C++ episode saw and did, for the tests' references
struct Trace {
  std::vector<float> obs;
  std::vector<uint8_t> masks;
  std::vector<int> actions;
  std::vector<double> rewards;
};

py::dict TraceDict(const Trace& t, int obs_dim, int num_actions, const hrc::EpisodeStats& stats,
                   uint64_t seed) {
  const py::ssize_t n = static_cast<py::ssize_t>(t.actions.size());
  py::array_t<float> obs({n, py::ssize_t(obs_dim)});
  std::copy(t.obs.begin(), t.obs.end(), obs.mutable_data());
  py::array_t<bool> masks({n, py::ssize_t(num_actions)});
  std::copy(t.masks.begin(), t.masks.end(), masks.mutable_data());
  py::dict d;
  d["obs"] = obs;
  d["masks"] = masks;
  d["actions"] = Copy(t.actions.data(), t.actions.size());
  d["rewards"] = Copy(t.rewards.data(), t.rewards.size());
  d["episode"] = EpisodeDict(stats, seed);
  return d;
}

// the C++ episode loop (RunEpisode) on a fresh environment: from the reset of `seed`, `policy`
// acts; after `fork_after` decisions (if >= 0) the state is forked into a second fresh
// environment with `human_seed`, which runs on to the end; the trace is of the environment that
// ends the episode, from its first decision (the fork's decisions after the fork point)
py::dict ReferenceEpisode(const hrc::Config& config, const std::string& policy_name, uint64_t seed,
                          int fork_after, uint64_t human_seed) {
  if (fork_after == 0 || fork_after < -1) {
    throw std::invalid_argument("fork_after: -1 (no fork) or at least 1");
  }
  hrc::CheckEnvironment(config);
  auto cell = hrc::CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const hrc::Planner>(cell, config.robot);
  std::unique_ptr<hrc::Policy> policy = hrc::ResolvePolicy(policy_name, config, "policy")();
  hrc::Env env(cell, planner, config);
  Trace t;
  auto record = [&](const hrc::Env& e, const hrc::Observation& obs, const hrc::ActionMask& mask) {
    const int a = policy->Act(e, obs, mask);
    t.obs.insert(t.obs.end(), obs.begin(), obs.end());
    t.masks.insert(t.masks.end(), mask.begin(), mask.begin() + e.num_actions());
    t.actions.push_back(a);
    return a;
  };
  auto hook = [&](const hrc::EpisodeStep& s) {
    t.rewards.push_back(s.result->reward);
    return fork_after < 0 || s.index + 1 < fork_after;
  };
  py::gil_scoped_release release;
  policy->Reset(seed);
  hrc::EpisodeRun run = hrc::RunEpisode(&env, record, seed, hook);
  if (fork_after < 0 || run.done) {
    py::gil_scoped_acquire acquire;
    return TraceDict(t, env.obs_dim(), env.num_actions(), run.stats, seed);
  }
  hrc::Env fork(cell, planner, config);
  fork.Fork(env.Snapshot(), human_seed);
  t = Trace{};
  while (!fork.done()) {
    const hrc::Observation obs = fork.Observe();
    const int a = record(fork, obs, fork.action_mask());
    t.rewards.push_back(fork.Step(a).reward);
  }
  py::gil_scoped_acquire acquire;
  return TraceDict(t, fork.obs_dim(), fork.num_actions(), fork.stats(), seed);
}

hrc::Config MakeConfig(const std::string& path, const std::vector<std::string>& overrides) {
  return hrc::LoadConfig(path, overrides);
}

}  // namespace
}  // namespace hrc_python

PYBIND11_MODULE(_core, m) {
  namespace h = hrc_python;
  m.doc() = "HRC Twin's C++ core (the package hrc_twin wraps it; docs/python.md).";
  hrc::InstallMujocoHandlers();

  // bad input: ValueError subclasses carrying the app's message
  py::register_exception<hrc::ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<hrc::CellError>(m, "CellError", PyExc_ValueError);
  py::register_exception<hrc::ModelError>(m, "ModelError", PyExc_ValueError);
  py::register_exception<hrc::CheckpointError>(m, "CheckpointError", PyExc_ValueError);
  py::register_exception<hrc::PolicyNameError>(m, "PolicyNameError", PyExc_ValueError);
  py::register_exception<hrc::RenderError>(m, "RenderError", PyExc_RuntimeError);
  py::register_exception<hrc::IoError>(m, "IoError", PyExc_OSError);

  py::class_<hrc::Config>(m, "Config", "A validated configuration (configs/default.yaml's keys).")
      .def(py::init(&h::MakeConfig), py::arg("path") = "",
           py::arg("overrides") = std::vector<std::string>{},
           "Loads the embedded defaults, then the YAML file `path` (if not empty), then the "
           "`section.key=value` overrides, and validates the result (ConfigError naming the "
           "file, key and accepted range).")
      .def(
          "with_overrides",
          [](const hrc::Config& c, const std::vector<std::string>& overrides) {
            hrc::Config out = c;
            for (const std::string& o : overrides) hrc::ApplyOverride(o, &out);
            hrc::Validate(out);
            return out;
          },
          "Returns a copy with `section.key=value` overrides applied and validated.")
      .def("yaml", &hrc::ToYaml, "Returns the resolved config as YAML.")
      .def(
          "keys",
          [](const hrc::Config& c) {
            py::list out;
            for (const hrc::ConfigKeyInfo& k : hrc::DescribeConfig(c)) {
              out.append(py::make_tuple(k.key, k.range, k.value));
            }
            return out;
          },
          "Returns every key as (key, accepted values, value as text).")
      .def_property_readonly(
          "perception",
          [](const hrc::Config& c) { return hrc::PerceptionModeName(c.perception.mode); })
      .def_property_readonly("physics",
                             [](const hrc::Config& c) { return hrc::PhysicsName(c.env.physics); })
      .def_property_readonly("cell", [](const hrc::Config& c) { return c.env.cell; })
      .def_property_readonly(
          "cell_name", [](const hrc::Config& c) { return hrc::Cell::Load(c.env.cell)->name(); })
      .def_property_readonly("obs_dim",
                             [](const hrc::Config& c) {
                               return hrc::ObsDim(*hrc::Cell::Load(c.env.cell), c.perception.mode);
                             })
      .def_property_readonly(
          "num_actions",
          [](const hrc::Config& c) { return hrc::Cell::Load(c.env.cell)->num_actions(); })
      .def_property_readonly(
          "action_names",
          [](const hrc::Config& c) { return h::ActionNames(*hrc::Cell::Load(c.env.cell)); })
      .def_property_readonly("observation_table", [](const hrc::Config& c) {
        return h::ObservationTableList(*hrc::Cell::Load(c.env.cell), c.perception.mode);
      });

  py::class_<h::PyEnvState>(m, "EnvState",
                            "An environment's complete state (the twin's and the decision "
                            "process's) and its episode's seed: a value to restore or fork from.")
      .def("to_bytes", [](const h::PyEnvState& s) { return py::bytes(h::StateBytes(s)); })
      .def("__copy__", [](const h::PyEnvState& s) { return s; })
      .def("__deepcopy__", [](const h::PyEnvState& s, py::dict) { return s; })
      .def_property_readonly("seed", [](const h::PyEnvState& s) { return s.seed; })
      .def_property_readonly("time", [](const h::PyEnvState& s) { return s.state.twin.logic.time; })
      .def_property_readonly("done", [](const h::PyEnvState& s) { return s.state.logic.done; });

  py::class_<h::PyEnv>(m, "Env")
      .def(py::init<const hrc::Config&>(), py::arg("config"))
      .def("reset", &h::PyEnv::Reset, py::arg("seed"))
      .def("step", &h::PyEnv::Step, py::arg("action"))
      .def("observe", &h::PyEnv::Observe)
      .def("action_mask", &h::PyEnv::Mask)
      .def("snapshot", &h::PyEnv::Snapshot)
      .def("restore", &h::PyEnv::Restore, py::arg("state"))
      .def("fork", &h::PyEnv::Fork, py::arg("state"), py::arg("human_seed"))
      .def("state_from_bytes", &h::PyEnv::StateFromBytes, py::arg("data"))
      .def("render", &h::PyEnv::Render, py::arg("label") = "python")
      .def("close", &h::PyEnv::Close)
      .def("episode", &h::PyEnv::Episode)
      .def_property_readonly("done", &h::PyEnv::done)
      .def_property_readonly("obs_dim", &h::PyEnv::obs_dim)
      .def_property_readonly("num_actions", &h::PyEnv::num_actions)
      .def_property_readonly("sim_time_s", [](const h::PyEnv& e) { return e.env().twin().time(); })
      .def_property_readonly("config", &h::PyEnv::config);

  py::class_<h::PyVecEnv>(m, "VecEnv")
      .def(py::init<const hrc::Config&, int, int, uint64_t>(), py::arg("config"),
           py::arg("num_envs"), py::arg("threads") = 0, py::arg("seed") = 0)
      .def("reset", &h::PyVecEnv::Reset, py::arg("seed") = py::none())
      .def("step", &h::PyVecEnv::Step, py::arg("actions"))
      .def("finished", &h::PyVecEnv::Finished)
      .def(
          "bench_random", &h::PyVecEnv::BenchRandom, py::arg("steps"), py::arg("seed") = 0,
          "Steps `steps` times with uniformly drawn valid actions chosen in C++ and returns the "
          "wall seconds: the C++ VecEnv's rate beside the Python loop's (scripts/bench_python.py).")
      .def(
          "buffers",
          [](py::object self) {
            const h::PyVecEnv& v = self.cast<const h::PyVecEnv&>();
            const hrc::VecEnv& e = v.env();
            const py::ssize_t n = e.num_envs(), d = e.obs_dim(), a = e.num_actions();
            py::dict b;
            b["obs"] = v.View(self, e.obs(), {n, d}, "float32");
            b["action_mask"] = v.View(self, e.action_mask(), {n, a}, "bool");
            b["reward"] = v.View(self, e.reward(), {n}, "float32");
            b["terminated"] = v.View(self, e.terminated(), {n}, "bool");
            b["truncated"] = v.View(self, e.truncated(), {n}, "bool");
            b["final_obs"] = v.View(self, e.final_obs(), {n, d}, "float32");
            return b;
          },
          "Returns the batch buffers as NumPy views (no copies; the next step overwrites them).")
      .def_property_readonly("num_envs", &h::PyVecEnv::num_envs)
      .def_property_readonly("obs_dim", &h::PyVecEnv::obs_dim)
      .def_property_readonly("num_actions", &h::PyVecEnv::num_actions)
      .def_property_readonly("threads", &h::PyVecEnv::threads)
      .def_property_readonly("seed", &h::PyVecEnv::seed)
      .def_property_readonly("physics_faults",
                             [](const h::PyVecEnv& v) { return v.env().physics_faults(); })
      .def_property_readonly("config", &h::PyVecEnv::config);

  py::class_<h::PyPolicy>(m, "Policy")
      .def(py::init<const std::string&, const hrc::Config&>(), py::arg("name"), py::arg("config"))
      .def("reset", &h::PyPolicy::Reset, py::arg("seed"))
      .def("act", &h::PyPolicy::Act, py::arg("env"))
      .def("predict", &h::PyPolicy::Predict, py::arg("obs"), py::arg("mask"))
      .def("evaluate", &h::PyPolicy::Evaluate, py::arg("obs"), py::arg("mask"))
      .def_property_readonly("name", &h::PyPolicy::name)
      .def_property_readonly("label", &h::PyPolicy::label)
      .def_property_readonly("learned", &h::PyPolicy::learned);

  m.def(
      "policy_names",
      [] {
        py::list out;
        for (const hrc::RegisteredPolicy& p : hrc::PolicyRegistry()) {
          out.append(py::make_tuple(
              p.name, p.kind == hrc::PolicyKind::kPlanner ? "planner" : "baseline", p.doc));
        }
        return out;
      },
      "Returns the policy registry as (name, kind, doc).");
  m.def("episode_columns", &h::EpisodeColumns,
        "Returns the per-episode columns of hrc_eval --csv after policy, physics and seed.");
  m.def(
      "export_network", &h::ExportNetworkDict, py::arg("path"), py::arg("config"),
      "Returns a trained run's network as arrays (checked against the config's layout and cell).");
  m.def("reference_episode", &h::ReferenceEpisode, py::arg("config"), py::arg("policy"),
        py::arg("seed"), py::arg("fork_after") = -1, py::arg("human_seed") = 0,
        "The C++ episode loop's trace (observations, masks, actions, rewards, episode), for "
        "tests: from the reset of `seed` the policy acts; with fork_after >= 0, the state after "
        "that many decisions is forked with `human_seed` into a fresh environment that runs to "
        "the end (the trace is then the fork's).");
}
