#include "hrc/ppo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hrc/file_io.h"
#include "hrc/gae.h"
#include "hrc/rng.h"
#include "ppo_math.h"

namespace hrc {
namespace {

// version 1: the learner's archive alone; 2: inside an envelope with a checksum, plus run state
constexpr int64_t kCheckpointVersion = 2;
constexpr int64_t kEnvelopeTag = 0x4852437450544b31;  // "HRCtPTK1"

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

torch::Tensor FloatRows(const float* data, int rows, int cols) {
  return torch::from_blob(const_cast<float*>(data), {rows, cols}, torch::kFloat).clone();
}

torch::Tensor MaskRows(const uint8_t* data, int rows, int cols) {
  return torch::from_blob(const_cast<uint8_t*>(data), {rows, cols}, torch::kUInt8).to(torch::kBool);
}

// a byte string as a uint8 tensor
torch::Tensor Bytes(const std::string& bytes) {
  return torch::from_blob(const_cast<char*>(bytes.data()), {int64_t(bytes.size())}, torch::kUInt8)
      .clone();
}

// a uint8 tensor of a checkpoint back into a byte string
std::string FromBytes(const std::string& path, const std::string& what, torch::Tensor t) {
  if (t.scalar_type() != torch::kUInt8 || t.dim() != 1) {
    throw CheckpointError(path + ": " + what + " is not a byte string");
  }
  t = t.contiguous();
  return std::string(reinterpret_cast<const char*>(t.data_ptr<uint8_t>()), t.numel());
}

}  // namespace

struct PpoTrainer::Impl {
  LearnerConfig cfg;
  int obs_dim, n_actions;
  learner::ActorCritic net;
  std::unique_ptr<torch::optim::Adam> optimizer;
  Rng rng;
  long timesteps = 0;
  int updates = 0;
  std::vector<uint8_t> last_episode_starts;  // per env, 1 before the first step

  Impl(const LearnerConfig& c, int obs, int actions, uint64_t seed)
      : cfg(c), obs_dim(obs), n_actions(actions), net(nullptr), rng(seed) {
    torch::set_num_threads(1);
    torch::manual_seed(seed);
    net = learner::ActorCritic(obs_dim, n_actions, cfg.hidden);
    optimizer = std::make_unique<torch::optim::Adam>(
        net->parameters(), torch::optim::AdamOptions(cfg.learning_rate).eps(1e-5));
  }

  void SetLearningRate(double lr) {
    for (auto& group : optimizer->param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    }
  }
};

PpoTrainer::PpoTrainer(const LearnerConfig& config, int obs_dim, int num_actions, uint64_t seed)
    : impl_(std::make_unique<Impl>(config, obs_dim, num_actions, seed)) {}

PpoTrainer::~PpoTrainer() = default;

long PpoTrainer::timesteps() const { return impl_->timesteps; }

UpdateMetrics PpoTrainer::Iterate(BatchEnv* env) {
  Impl& m = *impl_;
  const LearnerConfig& c = m.cfg;
  const int N = env->num_envs(), T = c.n_steps, D = m.obs_dim, A = m.n_actions;
  if (env->obs_dim() != D || env->num_actions() != A) {
    throw std::invalid_argument("PpoTrainer: environment shape does not match the network");
  }
  if (m.last_episode_starts.size() != static_cast<size_t>(N)) m.last_episode_starts.assign(N, 1);
  UpdateMetrics out;

  // learning rate: constant, or linear to zero over total_steps
  double lr = c.learning_rate;
  if (c.anneal_lr) lr *= std::max(0.0, 1.0 - double(m.timesteps) / c.total_steps);
  m.SetLearningRate(lr);
  out.learning_rate = lr;

  // rollout: [T][N] buffers
  double t0 = Now();
  std::vector<float> obs(size_t(T) * N * D), rewards(size_t(T) * N), values(size_t(T) * N),
      log_probs(size_t(T) * N), advantages(size_t(T) * N), returns(size_t(T) * N);
  std::vector<uint8_t> masks(size_t(T) * N * A), starts(size_t(T) * N);
  std::vector<int64_t> actions(size_t(T) * N);
  std::vector<int> step_actions(N);
  {
    torch::NoGradGuard no_grad;
    for (int t = 0; t < T; ++t) {
      std::copy(env->obs(), env->obs() + N * D, obs.begin() + size_t(t) * N * D);
      std::copy(env->action_mask(), env->action_mask() + N * A, masks.begin() + size_t(t) * N * A);
      std::copy(m.last_episode_starts.begin(), m.last_episode_starts.end(),
                starts.begin() + size_t(t) * N);
      torch::Tensor o = FloatRows(env->obs(), N, D);
      learner::MaskedCategorical dist(m.net->Logits(o), MaskRows(env->action_mask(), N, A));
      torch::Tensor v = m.net->Value(o);
      torch::Tensor probs = dist.probs.to(torch::kDouble).contiguous();
      const double* p = probs.data_ptr<double>();
      for (int i = 0; i < N; ++i) {
        int a = m.rng.Categorical(p + size_t(i) * A, A);
        if (!env->action_mask()[i * A + a]) {
          throw std::logic_error("PpoTrainer: sampled an invalid action");
        }
        step_actions[i] = a;
        actions[size_t(t) * N + i] = a;
      }
      torch::Tensor lp =
          dist.LogProb(torch::from_blob(actions.data() + size_t(t) * N, {N}, torch::kInt64));
      std::copy(v.data_ptr<float>(), v.data_ptr<float>() + N, values.begin() + size_t(t) * N);
      std::copy(lp.data_ptr<float>(), lp.data_ptr<float>() + N, log_probs.begin() + size_t(t) * N);

      env->Step(step_actions.data());
      float* r = rewards.data() + size_t(t) * N;
      std::copy(env->reward(), env->reward() + N, r);
      bool any_truncated = false;
      for (int i = 0; i < N; ++i) any_truncated |= env->truncated()[i] && !env->terminated()[i];
      if (any_truncated) {  // bootstrap truncated episodes from V(final observation)
        torch::Tensor fv = m.net->Value(FloatRows(env->final_obs(), N, D));
        AddTruncationBootstrap(r, env->terminated(), env->truncated(), fv.data_ptr<float>(), N,
                               c.gamma);
      }
      for (int i = 0; i < N; ++i) {
        m.last_episode_starts[i] = env->terminated()[i] || env->truncated()[i];
      }
    }
    torch::Tensor last_v = m.net->Value(FloatRows(env->obs(), N, D));
    ComputeGae(rewards.data(), values.data(), starts.data(), last_v.data_ptr<float>(),
               m.last_episode_starts.data(), T, N, c.gamma, c.gae_lambda, advantages.data(),
               returns.data());
  }
  m.timesteps += long(T) * N;
  out.collect_s = Now() - t0;

  // update: n_epochs over shuffled minibatches
  t0 = Now();
  const int64_t B = int64_t(T) * N;
  torch::Tensor all_obs = torch::from_blob(obs.data(), {B, D}, torch::kFloat);
  torch::Tensor all_masks = torch::from_blob(masks.data(), {B, A}, torch::kUInt8).to(torch::kBool);
  torch::Tensor all_actions = torch::from_blob(actions.data(), {B}, torch::kInt64);
  torch::Tensor all_logp = torch::from_blob(log_probs.data(), {B}, torch::kFloat);
  torch::Tensor all_values = torch::from_blob(values.data(), {B}, torch::kFloat);
  torch::Tensor all_adv = torch::from_blob(advantages.data(), {B}, torch::kFloat);
  torch::Tensor all_ret = torch::from_blob(returns.data(), {B}, torch::kFloat);
  std::vector<int64_t> order(B);
  double pg_sum = 0, vf_sum = 0, ent_sum = 0, clip_sum = 0, kl_sum = 0;
  int batches = 0;
  bool keep_training = true;
  for (int epoch = 0; epoch < c.n_epochs && keep_training; ++epoch) {
    for (int64_t i = 0; i < B; ++i) order[i] = i;
    for (int64_t i = B - 1; i > 0; --i) std::swap(order[i], order[m.rng.Next() % (i + 1)]);
    for (int64_t start = 0; start < B; start += c.batch_size) {
      int64_t n = std::min<int64_t>(c.batch_size, B - start);
      torch::Tensor idx = torch::from_blob(order.data() + start, {n}, torch::kInt64);
      torch::Tensor o = all_obs.index_select(0, idx);
      learner::MaskedCategorical dist(m.net->Logits(o), all_masks.index_select(0, idx));
      torch::Tensor logp = dist.LogProb(all_actions.index_select(0, idx));
      torch::Tensor v = m.net->Value(o);
      torch::Tensor adv = all_adv.index_select(0, idx);
      if (c.normalize_advantage && n > 1) adv = (adv - adv.mean()) / (adv.std() + 1e-8);
      learner::PpoLosses l = learner::ComputePpoLosses(
          logp, all_logp.index_select(0, idx), adv, v, all_values.index_select(0, idx),
          all_ret.index_select(0, idx), dist.Entropy(), c.clip_range, c.clip_range_vf, c.ent_coef,
          c.vf_coef);
      kl_sum += l.approx_kl;
      if (c.target_kl > 0 && l.approx_kl > 1.5 * c.target_kl) {
        keep_training = false;
        break;
      }
      m.optimizer->zero_grad();
      l.total.backward();
      torch::nn::utils::clip_grad_norm_(m.net->parameters(), c.max_grad_norm);
      m.optimizer->step();
      pg_sum += l.policy.item<double>();
      vf_sum += l.value.item<double>();
      ent_sum += l.entropy.item<double>();
      clip_sum += l.clip_fraction;
      ++batches;
    }
    ++out.epochs;
  }
  ++m.updates;
  out.update = m.updates;
  out.timesteps = m.timesteps;
  if (batches > 0) {
    out.policy_loss = pg_sum / batches;
    out.value_loss = vf_sum / batches;
    out.entropy = -ent_sum / batches;
    out.clip_fraction = clip_sum / batches;
    out.approx_kl = kl_sum / batches;
  }
  {
    torch::Tensor var_y = all_ret.var();
    out.explained_variance =
        var_y.item<double>() == 0 ? 0 : 1 - ((all_ret - all_values).var() / var_y).item<double>();
  }
  out.update_s = Now() - t0;
  return out;
}

void PpoTrainer::Predict(const float* obs, const uint8_t* mask, int n, int* actions) const {
  torch::NoGradGuard no_grad;
  learner::MaskedCategorical dist(impl_->net->Logits(FloatRows(obs, n, impl_->obs_dim)),
                                  MaskRows(mask, n, impl_->n_actions));
  torch::Tensor mode = dist.Mode();
  for (int i = 0; i < n; ++i) actions[i] = static_cast<int>(mode[i].item<int64_t>());
}

std::vector<float> PpoTrainer::Parameters() const {
  std::vector<float> out;
  for (const torch::Tensor& p : impl_->net->parameters()) {
    torch::Tensor f = p.detach().flatten().contiguous();
    out.insert(out.end(), f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
  }
  return out;
}

void PpoTrainer::SetParameters(const std::vector<float>& values) {
  torch::NoGradGuard no_grad;
  size_t at = 0;
  for (torch::Tensor& p : impl_->net->parameters()) {
    const size_t n = p.numel();
    if (at + n > values.size()) throw std::invalid_argument("SetParameters: too few values");
    p.copy_(torch::from_blob(const_cast<float*>(values.data() + at), p.sizes(), torch::kFloat));
    at += n;
  }
  if (at != values.size()) throw std::invalid_argument("SetParameters: too many values");
}

void PpoTrainer::Save(const std::string& path, const BatchEnv* env,
                      const std::string& run_state) const {
  const Impl& m = *impl_;
  torch::serialize::OutputArchive a;
  a.write("meta", torch::tensor({kCheckpointVersion, int64_t(m.obs_dim), int64_t(m.n_actions),
                                 int64_t(m.cfg.hidden)}));
  torch::serialize::OutputArchive model, optim;
  m.net->save(model);
  m.optimizer->save(optim);
  a.write("model", model);
  a.write("optimizer", optim);
  std::array<uint64_t, 4> s = m.rng.state();
  std::vector<int64_t> words(s.begin(), s.end());
  a.write("rng", torch::tensor(words));
  a.write("progress", torch::tensor({int64_t(m.timesteps), int64_t(m.updates)}));
  std::vector<int64_t> starts(m.last_episode_starts.begin(), m.last_episode_starts.end());
  a.write("last_episode_starts", torch::tensor(starts.empty() ? std::vector<int64_t>{} : starts));
  std::vector<std::string> env_state = env ? env->SaveState() : std::vector<std::string>{};
  a.write("env_count", torch::tensor({int64_t(env_state.size())}));
  for (size_t i = 0; i < env_state.size(); ++i) {
    // the environment's snapshot as raw bytes
    a.write("env_state_" + std::to_string(i), Bytes(env_state[i]));
  }
  a.write("run_state", Bytes(run_state));
  // the envelope: the archive above as one byte string and its checksum
  std::ostringstream inner;
  a.save_to(inner);
  const std::string payload = inner.str();
  torch::serialize::OutputArchive envelope;
  envelope.write("format", torch::tensor({kEnvelopeTag, kCheckpointVersion}));
  envelope.write("payload", Bytes(payload));
  envelope.write("checksum", torch::tensor({static_cast<int64_t>(Fnv1a64(payload))}));
  std::ostringstream file;
  envelope.save_to(file);
  WriteFileAtomic(path, file.str());
}

namespace {

// An opened checkpoint: the archive that holds the learner, and the bytes it was read from.
struct OpenedCheckpoint {
  torch::serialize::InputArchive archive;
  std::shared_ptr<const std::string> bytes;  // the archive's serialized form
  bool legacy = false;                       // version 1: no checksum, no run state
};

// reads `path`, checks the envelope's checksum and opens the archive inside
OpenedCheckpoint OpenCheckpoint(const std::string& path) {
  std::string file;
  try {
    file = ReadFile(path, "checkpoint");
  } catch (const IoError& e) {
    throw CheckpointError(e.what());
  }
  OpenedCheckpoint out;
  try {
    torch::serialize::InputArchive envelope;
    envelope.load_from(file.data(), file.size());
    torch::Tensor format, payload, checksum;
    if (!envelope.try_read("format", format)) {
      // version 1 wrote the learner's archive directly, without an envelope
      out.archive.load_from(file.data(), file.size());
      out.bytes = std::make_shared<const std::string>(std::move(file));
      out.legacy = true;
      return out;
    }
    if (format.numel() != 2 || format[0].item<int64_t>() != kEnvelopeTag) {
      throw CheckpointError(path + ": not a HRC Twin checkpoint (unknown envelope)");
    }
    if (format[1].item<int64_t>() != kCheckpointVersion) {
      throw CheckpointError(path + ": checkpoint version " +
                            std::to_string(format[1].item<int64_t>()) +
                            " not supported (this build reads versions 1 and " +
                            std::to_string(kCheckpointVersion) + ")");
    }
    if (!envelope.try_read("payload", payload) || !envelope.try_read("checksum", checksum) ||
        payload.scalar_type() != torch::kUInt8 || checksum.numel() != 1) {
      throw CheckpointError(path + ": checkpoint is incomplete (no payload or checksum)");
    }
    payload = payload.contiguous();
    auto data = std::make_shared<std::string>(reinterpret_cast<const char*>(payload.data_ptr()),
                                              payload.numel());
    const uint64_t stored = static_cast<uint64_t>(checksum[0].item<int64_t>());
    const uint64_t computed = Fnv1a64(*data);
    if (stored != computed) {
      throw CheckpointError(path + ": checksum mismatch (stored " + HexDigest(stored) +
                            ", computed " + HexDigest(computed) + "): the file is damaged");
    }
    out.archive.load_from(data->data(), data->size());
    out.bytes = std::move(data);
  } catch (const c10::Error&) {
    throw CheckpointError(path + ": not a HRC Twin checkpoint (corrupt or wrong format)");
  }
  return out;
}

// checks the metadata; returns the hidden width the checkpoint was trained with
int CheckShape(const std::string& path, torch::serialize::InputArchive& a, int obs_dim,
               int n_actions, int hidden) {
  torch::Tensor meta;
  if (!a.try_read("meta", meta) || meta.scalar_type() != torch::kLong || meta.dim() != 1) {
    throw CheckpointError(path + ": not a HRC Twin checkpoint (no metadata)");
  }
  auto v = meta.accessor<int64_t, 1>();
  if (meta.numel() != 4 || v[0] < 1 || v[0] > kCheckpointVersion) {
    throw CheckpointError(path + ": checkpoint version not supported");
  }
  if (v[1] != obs_dim || v[2] != n_actions || (hidden > 0 && v[3] != hidden)) {
    throw CheckpointError(path + ": checkpoint has obs_dim " + std::to_string(v[1]) +
                          ", n_actions " + std::to_string(v[2]) + ", hidden " +
                          std::to_string(v[3]) + "; expected obs_dim " + std::to_string(obs_dim) +
                          ", n_actions " + std::to_string(n_actions) +
                          (hidden > 0 ? ", hidden " + std::to_string(hidden) : ""));
  }
  if (v[3] < 1 || v[3] > 65536) {
    throw CheckpointError(path + ": checkpoint has hidden width " + std::to_string(v[3]));
  }
  return static_cast<int>(v[3]);
}

// refuses a network holding NaN or Inf: it would act on garbage
void CheckFinite(const std::string& path, const learner::ActorCritic& net) {
  for (const auto& p : net->named_parameters()) {
    if (!torch::isfinite(p.value()).all().item<bool>()) {
      throw CheckpointError(path + ": parameter '" + p.key() +
                            "' holds NaN or Inf values; the checkpoint is refused");
    }
  }
}

}  // namespace

std::string PpoTrainer::Load(const std::string& path, BatchEnv* env) {
  Impl& m = *impl_;
  OpenedCheckpoint opened = OpenCheckpoint(path);
  torch::serialize::InputArchive& a = opened.archive;
  CheckShape(path, a, m.obs_dim, m.n_actions, m.cfg.hidden);
  if (opened.legacy && env) {
    throw CheckpointError(path +
                          ": written by an older version (no checksum, no environment "
                          "snapshots); it can be evaluated but not resumed");
  }
  std::string run_state;
  try {
    torch::serialize::InputArchive model, optim;
    a.read("model", model);
    a.read("optimizer", optim);
    m.net->load(model);
    CheckFinite(path, m.net);
    m.optimizer->load(optim);
    torch::Tensor rng, progress, starts, count, run;
    a.read("rng", rng);
    a.read("progress", progress);
    a.read("last_episode_starts", starts);
    a.read("env_count", count);
    std::array<uint64_t, 4> s;
    for (int i = 0; i < 4; ++i) s[i] = static_cast<uint64_t>(rng[i].item<int64_t>());
    m.rng.set_state(s);
    m.timesteps = progress[0].item<int64_t>();
    m.updates = static_cast<int>(progress[1].item<int64_t>());
    m.last_episode_starts.clear();
    for (int64_t i = 0; i < starts.numel(); ++i) {
      m.last_episode_starts.push_back(static_cast<uint8_t>(starts[i].item<int64_t>()));
    }
    if (!opened.legacy) {
      a.read("run_state", run);
      run_state = FromBytes(path, "run state", run);
    }
    if (env) {
      const int64_t n = count[0].item<int64_t>();
      if (n == 0) {
        throw CheckpointError(path +
                              ": holds no environment state; it can be evaluated but not "
                              "resumed");
      }
      std::vector<std::string> env_state(n);
      for (size_t i = 0; i < env_state.size(); ++i) {
        torch::Tensor e;
        a.read("env_state_" + std::to_string(i), e);
        env_state[i] = FromBytes(path, "environment state " + std::to_string(i), e);
      }
      env->LoadState(env_state);
    }
  } catch (const c10::Error& e) {
    throw CheckpointError(path + ": checkpoint is incomplete or corrupt");
  } catch (const std::invalid_argument& e) {
    throw CheckpointError(path + ": " + e.what());
  }
  return run_state;
}

std::string ReadCheckpointRunState(const std::string& path) {
  OpenedCheckpoint opened = OpenCheckpoint(path);
  if (opened.legacy) {
    throw CheckpointError(path +
                          ": written by an older version (no checksum, no environment "
                          "snapshots); it can be evaluated but not resumed");
  }
  torch::Tensor run;
  try {
    opened.archive.read("run_state", run);
  } catch (const c10::Error&) {
    throw CheckpointError(path + ": checkpoint is incomplete or corrupt");
  }
  return FromBytes(path, "run state", run);
}

std::string CheckpointPath(const std::string& path) {
  if (std::filesystem::is_directory(path)) return (std::filesystem::path(path) / "checkpoint.pt");
  return path;
}

namespace {

// acts with the most likely valid action of a trained actor, or samples it
class TrainedPolicy : public Policy {
 public:
  TrainedPolicy(const std::string& bytes, int hidden, bool sample)
      : net_(kObsDim, kNumActions, hidden), sample_(sample) {
    torch::set_num_threads(1);
    torch::serialize::InputArchive a, model;
    a.load_from(bytes.data(), bytes.size());
    a.read("model", model);
    net_->load(model);
    net_->eval();
  }
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override {
    (void)env;
    torch::NoGradGuard no_grad;
    torch::Tensor o = torch::from_blob(const_cast<float*>(obs.data()), {1, kObsDim}, torch::kFloat);
    uint8_t m[kNumActions];
    for (int a = 0; a < kNumActions; ++a) m[a] = mask[a];
    learner::MaskedCategorical dist(net_->Logits(o), MaskRows(m, 1, kNumActions));
    if (!sample_) return static_cast<int>(dist.Mode().item<int64_t>());
    // inverse CDF over the valid actions only, so a masked action is never returned
    torch::Tensor probs = dist.probs.reshape({kNumActions}).to(torch::kDouble);
    const double* p = probs.data_ptr<double>();
    double total = 0;
    for (int a = 0; a < kNumActions; ++a) total += mask[a] ? p[a] : 0;
    double u = rng_.Uniform() * total, c = 0;
    int last = -1;
    for (int a = 0; a < kNumActions; ++a) {
      if (!mask[a]) continue;
      last = a;
      c += p[a];
      if (u < c) return a;
    }
    return last;
  }
  void Reset(uint64_t seed) override { rng_.Seed(seed ^ 0x5a3b1e5eedULL); }
  std::optional<double> Value(const Observation& obs) override {
    torch::NoGradGuard no_grad;
    torch::Tensor o = torch::from_blob(const_cast<float*>(obs.data()), {1, kObsDim}, torch::kFloat);
    return net_->Value(o).item<double>();
  }
  const learner::ActorCritic& net() const { return net_; }

 private:
  learner::ActorCritic net_;
  bool sample_;
  Rng rng_;
};

}  // namespace

std::function<std::unique_ptr<Policy>()> TrainedPolicyFactory(const std::string& path,
                                                              bool sample_actions) {
  const std::string file = CheckpointPath(path);
  OpenedCheckpoint opened = OpenCheckpoint(file);
  const int hidden = CheckShape(file, opened.archive, kObsDim, kNumActions, 0);
  std::shared_ptr<const std::string> bytes = opened.bytes;
  try {
    TrainedPolicy check(*bytes, hidden, sample_actions);
    CheckFinite(file, check.net());
  } catch (const c10::Error&) {
    throw CheckpointError(file + ": checkpoint model does not load");
  }
  return [bytes, hidden, sample_actions] {
    return std::make_unique<TrainedPolicy>(*bytes, hidden, sample_actions);
  };
}

}  // namespace hrc
