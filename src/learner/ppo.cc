#include "hrc/ppo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "hrc/byte_io.h"
#include "hrc/distributed.h"
#include "hrc/file_io.h"
#include "hrc/gae.h"
#include "hrc/rng.h"
#include "network.h"
#include "ppo_grad.h"
#include "ppo_math.h"

namespace hrc {
namespace {

// version 1: the learner's archive alone; 2: inside an envelope with a checksum, plus run state;
// 3: the flat Adam state and one sampling stream per environment (2 evaluates, never resumes)
constexpr int64_t kCheckpointVersion = 3;
constexpr int64_t kEnvelopeTag = 0x4852437450544b31;  // "HRCtPTK1"

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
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

// The network a trainer or a checkpoint describes: `depth` hidden layers of `hidden` units per
// head, both heads reading the whole observation.
struct NetworkShape {
  int hidden = 64, depth = 2;
  Activation activation = Activation::kTanh;
};

learner::NetworkSpec SpecFor(int obs_dim, int n_actions, const NetworkShape& shape) {
  learner::NetworkOptions o;
  o.input_dim = obs_dim;
  o.num_actions = n_actions;
  o.actor_hidden = o.critic_hidden = std::vector<int>(shape.depth, shape.hidden);
  o.activation = shape.activation;
  return learner::MakeNetworkSpec(o);
}

NetworkShape ShapeOf(const LearnerConfig& c) { return {c.hidden, c.depth, c.activation}; }

}  // namespace

struct RolloutRows;

struct PpoTrainer::Impl {
  LearnerConfig cfg;
  int obs_dim, n_actions;
  std::string obs_layout;  // the observation layout's name, recorded in checkpoints
  uint64_t seed;
  // the network, described once: the torch module (checkpoints) and the Eigen passes
  // (collection and update) read the same spec
  learner::NetworkSpec spec;
  learner::ActorCritic net;
  // all parameters live in one flat tensor (the modules' parameters are views of it) that the
  // Eigen update step and the row forward pass of collection work on, in the spec's layout
  learner::PpoGradient gradient;
  torch::Tensor flat, flat_grad, adam_m, adam_v;
  int64_t adam_step = 0;
  Rng rng;                    // minibatch shuffling
  std::vector<Rng> env_rngs;  // action sampling, one stream per environment
  long timesteps = 0;
  int updates = 0;
  std::vector<uint8_t> last_episode_starts;  // per env, 1 before the first step
  // data-parallel: the process group (null: one process) and this rank's first global env
  Collective* group = nullptr;
  int first_env = 0;
  std::vector<float> reduce_buffer;  // a gradient and its statistics, all-reduced

  Impl(const LearnerConfig& c, int obs, int actions, uint64_t s, std::string layout)
      : cfg(c),
        obs_dim(obs),
        n_actions(actions),
        obs_layout(std::move(layout)),
        seed(s),
        spec(SpecFor(obs, actions, ShapeOf(c))),
        net(nullptr),
        gradient(spec),
        rng(s) {
    torch::set_num_threads(1);
    {
      // torch's default generator is global: trainers made at once on several threads (the
      // ranks of a test) must not interleave their draws
      static std::mutex init_mutex;
      std::lock_guard<std::mutex> lock(init_mutex);
      torch::manual_seed(seed);
      net = learner::ActorCritic(spec);
    }
    Flatten();
    adam_m = torch::zeros_like(flat);
    adam_v = torch::zeros_like(flat);
  }

  // makes every parameter a view of `flat`, keeping the values; needed again after loading a
  // module, which replaces the parameters' storage
  void Flatten() {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> params = net->parameters();
    int64_t total = 0;
    for (const torch::Tensor& p : params) total += p.numel();
    if (total != spec.size()) throw std::logic_error("PpoTrainer: parameter layout differs");
    flat = torch::empty({total});
    flat_grad = torch::zeros({total});
    int64_t at = 0;
    for (torch::Tensor& p : params) {
      const int64_t n = p.numel();
      flat.narrow(0, at, n).copy_(p.detach().flatten());
      p.set_data(flat.narrow(0, at, n).view(p.sizes()));
      at += n;
    }
  }

  // collects one rollout into `rows` with the row forward pass on the flat parameters (which
  // stay unchanged while the workers read them) and fills in its advantages and returns
  void Collect(BatchEnv* env, RolloutRows* rows);

  // imitation: every round's labelled rows, as rollout rows (the action column is the label)
  std::vector<float> imitation_rows;
  std::vector<uint8_t> imitation_masks;
  int imitation_round = 0;

  // checks `env` against the network and sizes the per-environment state for it
  void Prepare(const BatchEnv* env) {
    const size_t n = env->num_envs();
    if (env->obs_dim() != obs_dim || env->num_actions() != n_actions) {
      throw std::invalid_argument("PpoTrainer: environment shape does not match the network");
    }
    if (last_episode_starts.size() != n) last_episode_starts.assign(n, 1);
    if (env_rngs.size() != n) SeedEnvRngs(static_cast<int>(n));
  }

  // one optimizer step from flat_grad: global-norm clipping, then Adam at `lr`
  void ApplyGradient(double lr) {
    learner::ClipGradNorm(flat_grad.data_ptr<float>(), flat.numel(), cfg.max_grad_norm);
    learner::AdamStep(flat.data_ptr<float>(), flat_grad.data_ptr<float>(), adam_m.data_ptr<float>(),
                      adam_v.data_ptr<float>(), flat.numel(), ++adam_step, lr, 1e-5);
  }

  // one sampling stream per environment, seeded by the trainer's seed and the global index
  void SeedEnvRngs(int n) {
    env_rngs.clear();
    for (int i = 0; i < n; ++i) {
      env_rngs.emplace_back(seed ^ (0x9e3779b97f4a7c15ULL * (first_env + i + 1)));
    }
  }

  int world() const { return group ? group->world_size() : 1; }

  // data-parallel: the minibatches' advantage moments {mean, std} over all ranks' rows, for the
  // epoch's order (minibatches of `mb` rows); empty for one process
  std::vector<double> AdvantageMoments(const std::vector<float>& advantages,
                                       const std::vector<int64_t>& order, int64_t mb) const {
    if (!group || !cfg.normalize_advantage) return {};
    const int64_t B = static_cast<int64_t>(order.size());
    const int64_t batches = (B + mb - 1) / mb;
    std::vector<double> sums(3 * batches, 0.0);  // per minibatch: n, sum, sum of squares
    for (int64_t i = 0; i < B; ++i) {
      const double a = advantages[order[i]];
      double* m = sums.data() + 3 * (i / mb);
      m[0] += 1;
      m[1] += a;
      m[2] += a * a;
    }
    group->AllReduceSum(sums.data(), sums.size());
    std::vector<double> moments(2 * batches);
    for (int64_t k = 0; k < batches; ++k) {
      const double n = sums[3 * k], mean = sums[3 * k + 1] / n;
      const double var = n > 1 ? std::max(0.0, (sums[3 * k + 2] - n * mean * mean) / (n - 1)) : 0;
      moments[2 * k] = mean;
      moments[2 * k + 1] = std::sqrt(var);
    }
    return moments;
  }

  // data-parallel: turns flat_grad, this rank's mean over its `n` rows, into the mean over all
  // ranks' rows, and `stats` (this rank's means) into all ranks' means; no-op for one process
  void ReduceGradient(int n, std::initializer_list<double*> stats) {
    if (!group) return;
    const int64_t P = flat.numel();
    reduce_buffer.resize(P + stats.size() + 1);
    const float* g = flat_grad.data_ptr<float>();
    for (int64_t i = 0; i < P; ++i) reduce_buffer[i] = g[i] * n;
    size_t k = P;
    for (double* v : stats) reduce_buffer[k++] = static_cast<float>(*v * n);
    reduce_buffer[k] = static_cast<float>(n);
    group->AllReduceSum(reduce_buffer.data(), reduce_buffer.size());
    const double total = reduce_buffer[k];
    float* out = flat_grad.data_ptr<float>();
    for (int64_t i = 0; i < P; ++i) out[i] = static_cast<float>(reduce_buffer[i] / total);
    k = P;
    for (double* v : stats) *v = reduce_buffer[k++] / total;
  }
};

// The rollout buffers of one iteration, [T][N] rows, and the actor that fills them from the
// environments' worker threads: each call writes only its environment's rows and draws only
// from its environment's stream.
struct RolloutRows : RowActor {
  static constexpr int kAction = learner::kColAction, kLogProb = learner::kColLogProb,
                       kValue = learner::kColValue, kAdvantage = learner::kColAdvantage,
                       kReturn = learner::kColReturn;
  int N, D, A;
  double gamma;
  const learner::NetworkSpec& spec;
  const float* params;
  std::vector<Rng>& env_rngs;
  std::vector<uint8_t>& last_episode_starts;
  std::vector<float> packed;  // per row: obs (D), action, log prob, value, advantage, return
  std::vector<float> rewards, values, advantages, returns;
  std::vector<uint8_t> masks, starts;
  // imitation: the teacher's labels (BatchEnv::teacher_action), whether the teacher or the
  // student's most likely action acts, and per environment how often the student agreed
  const int* teacher = nullptr;
  bool teacher_acts = false;
  std::vector<long> agreed;

  RolloutRows(int t, int n, double g, const learner::NetworkSpec& network, const float* weights,
              std::vector<Rng>& rngs, std::vector<uint8_t>& starts_before)
      : N(n),
        D(network.input_dim),
        A(network.num_actions),
        gamma(g),
        spec(network),
        params(weights),
        env_rngs(rngs),
        last_episode_starts(starts_before),
        packed(size_t(t) * n * (D + learner::kRowExtra)),
        rewards(size_t(t) * n),
        values(size_t(t) * n),
        advantages(size_t(t) * n),
        returns(size_t(t) * n),
        masks(size_t(t) * n * A),
        starts(size_t(t) * n),
        agreed(n, 0) {}

  float* Row(size_t row) { return packed.data() + row * (D + learner::kRowExtra); }

  float Value(const float* obs) const {
    float v;
    learner::ForwardRow(spec, spec.critic, params, obs, &v);
    return v;
  }

  int Act(int env, int t, const float* obs, const uint8_t* mask) override {
    const size_t row = size_t(t) * N + env;
    float* r = Row(row);
    std::copy(obs, obs + D, r);
    std::copy(mask, mask + A, masks.begin() + row * A);
    starts[row] = last_episode_starts[env];
    std::vector<float> logits(A);
    learner::ForwardRow(spec, spec.actor, params, obs, logits.data());
    const float value = Value(obs);
    learner::RowDistribution dist(logits.data(), mask, A);
    int a;
    if (teacher) {
      const int label = teacher[env];
      if (label < 0 || label >= A || !mask[label]) {
        throw std::logic_error("PpoTrainer: the teacher chose an invalid action");
      }
      const int best = dist.Mode();
      agreed[env] += best == label;
      a = teacher_acts ? label : best;
      r[D + kAction] = static_cast<float>(label);
      r[D + kValue] = values[row] = value;
      return a;
    }
    a = env_rngs[env].Categorical(dist.probs.data(), A);
    if (!mask[a]) throw std::logic_error("PpoTrainer: sampled an invalid action");
    r[D + kAction] = static_cast<float>(a);
    r[D + kLogProb] = static_cast<float>(dist.LogProb(logits.data(), a));
    r[D + kValue] = values[row] = value;
    return a;
  }

  void Observe(int env, int t, float reward, bool terminated, bool truncated,
               const float* final_obs) override {
    // a truncated episode is bootstrapped from V(final observation)
    if (truncated && !terminated) reward += static_cast<float>(gamma * Value(final_obs));
    rewards[size_t(t) * N + env] = reward;
    last_episode_starts[env] = terminated || truncated;
  }
};

void PpoTrainer::Impl::Collect(BatchEnv* env, RolloutRows* rows) {
  const int N = rows->N, D = rows->D;
  const int T = static_cast<int>(rows->rewards.size() / N);
  env->Run(T, rows);
  std::vector<float> last_v(N);
  for (int i = 0; i < N; ++i) last_v[i] = rows->Value(env->obs() + size_t(i) * D);
  ComputeGae(rows->rewards.data(), rows->values.data(), rows->starts.data(), last_v.data(),
             last_episode_starts.data(), T, N, cfg.gamma, cfg.gae_lambda, rows->advantages.data(),
             rows->returns.data());
  for (size_t i = 0; i < rows->rewards.size(); ++i) {
    rows->Row(i)[D + RolloutRows::kAdvantage] = rows->advantages[i];
    rows->Row(i)[D + RolloutRows::kReturn] = rows->returns[i];
  }
}

PpoTrainer::PpoTrainer(const LearnerConfig& config, int obs_dim, int num_actions, uint64_t seed,
                       const std::string& obs_layout, Collective* group, int first_env)
    : impl_(std::make_unique<Impl>(config, obs_dim, num_actions, seed, obs_layout)) {
  if (group && group->world_size() > 1) {
    if (config.batch_size % group->world_size() != 0) {
      throw std::invalid_argument("learner.batch_size " + std::to_string(config.batch_size) +
                                  " is not a multiple of the world size " +
                                  std::to_string(group->world_size()) +
                                  " (each rank takes an equal share of every minibatch)");
    }
    impl_->group = group;
    impl_->first_env = first_env;
    // every rank starts from rank 0's parameters (as DDP broadcasts them)
    std::vector<float> p = Parameters();
    if (group->rank() != 0) std::fill(p.begin(), p.end(), 0.f);
    group->AllReduceSum(p.data(), p.size());
    SetParameters(p);
  }
}

uint64_t PpoTrainer::ParameterHash() const {
  const torch::Tensor& flat = impl_->flat;
  return Fnv1a64(std::string_view(reinterpret_cast<const char*>(flat.data_ptr<float>()),
                                  flat.numel() * sizeof(float)));
}

PpoTrainer::~PpoTrainer() = default;

long PpoTrainer::timesteps() const { return impl_->timesteps; }

ImitationMetrics PpoTrainer::Imitate(BatchEnv* env) {
  Impl& m = *impl_;
  const LearnerConfig& c = m.cfg;
  const int N = env->num_envs(), T = c.imitation_steps, A = m.n_actions;
  m.Prepare(env);
  if (!env->teacher_action()) {
    throw std::invalid_argument("PpoTrainer::Imitate: the environments have no teacher");
  }
  ImitationMetrics out;
  out.round = m.imitation_round;

  // collect: the teacher labels, the teacher (round 0) or the student acts
  double t0 = Now();
  RolloutRows rows(T, N, c.gamma, m.spec, m.flat.data_ptr<float>(), m.env_rngs,
                   m.last_episode_starts);
  rows.teacher = env->teacher_action();
  rows.teacher_acts = m.imitation_round == 0;
  m.Collect(env, &rows);
  double agreed[2] = {0, double(long(T) * N)};  // rows the student agreed on, rows
  for (long a : rows.agreed) agreed[0] += a;
  if (m.group) m.group->AllReduceSum(agreed, 2);
  out.agreement = agreed[0] / agreed[1];
  m.imitation_rows.insert(m.imitation_rows.end(), rows.packed.begin(), rows.packed.end());
  m.imitation_masks.insert(m.imitation_masks.end(), rows.masks.begin(), rows.masks.end());
  ++m.imitation_round;
  out.collect_s = Now() - t0;

  // fit actor and critic over all rounds' rows
  t0 = Now();
  const int64_t B = int64_t(m.imitation_masks.size()) / A;
  const int64_t mb = c.batch_size / m.world();  // this rank's share of a minibatch
  out.samples = B * m.world();
  learner::PpoCoefficients coef;
  coef.vf_coef = c.vf_coef;
  coef.imitation = true;
  std::vector<int64_t> order(B);
  for (int epoch = 0; epoch < c.imitation_epochs; ++epoch) {
    for (int64_t i = 0; i < B; ++i) order[i] = i;
    for (int64_t i = B - 1; i > 0; --i) std::swap(order[i], order[m.rng.Next() % (i + 1)]);
    double pg = 0, vf = 0, agree = 0;
    int batches = 0;
    for (int64_t start = 0; start < B; start += mb) {
      const int n = static_cast<int>(std::min<int64_t>(mb, B - start));
      learner::MinibatchStats l = m.gradient.Compute(
          m.flat.data_ptr<float>(), m.imitation_rows.data(), m.imitation_masks.data(),
          order.data() + start, n, coef, m.flat_grad.data_ptr<float>());
      m.ReduceGradient(n, {&l.policy, &l.value, &l.agreement});
      m.ApplyGradient(c.imitation_lr);
      pg += l.policy;
      vf += l.value;
      agree += l.agreement;
      ++batches;
    }
    out.policy_loss = pg / batches;
    out.value_loss = vf / batches;
    out.fitted_agreement = agree / batches;
  }
  out.fit_s = Now() - t0;
  return out;
}

void PpoTrainer::EndImitation() {
  Impl& m = *impl_;
  m.imitation_rows = {};
  m.imitation_masks = {};
  m.adam_m.zero_();
  m.adam_v.zero_();
  m.adam_step = 0;
}

UpdateMetrics PpoTrainer::Iterate(BatchEnv* env) {
  Impl& m = *impl_;
  const LearnerConfig& c = m.cfg;
  const int N = env->num_envs(), T = c.n_steps, D = m.obs_dim;
  m.Prepare(env);
  UpdateMetrics out;

  // learning rate: constant, or linear to zero over total_steps
  double lr = c.learning_rate;
  if (c.anneal_lr) lr *= std::max(0.0, 1.0 - double(m.timesteps) / c.total_steps);
  out.learning_rate = lr;

  // rollout: every environment acts with the row network in its own worker job
  double t0 = Now();
  RolloutRows rows(T, N, c.gamma, m.spec, m.flat.data_ptr<float>(), m.env_rngs,
                   m.last_episode_starts);
  m.Collect(env, &rows);
  const int64_t B = int64_t(T) * N, W = D + learner::kRowExtra;
  const int64_t mb = c.batch_size / m.world();  // this rank's share of a minibatch
  m.timesteps += long(T) * N * m.world();
  out.collect_s = Now() - t0;

  // update: n_epochs over shuffled minibatches, one gather per minibatch
  t0 = Now();
  learner::PpoCoefficients coef{c.clip_range, c.clip_range_vf, c.ent_coef, c.vf_coef,
                                c.normalize_advantage};
  std::vector<int64_t> order(B);
  double pg_sum = 0, vf_sum = 0, ent_sum = 0, clip_sum = 0, kl_sum = 0;
  int batches = 0;
  bool keep_training = true;
  for (int epoch = 0; epoch < c.n_epochs && keep_training; ++epoch) {
    for (int64_t i = 0; i < B; ++i) order[i] = i;
    for (int64_t i = B - 1; i > 0; --i) std::swap(order[i], order[m.rng.Next() % (i + 1)]);
    const std::vector<double> moments = m.AdvantageMoments(rows.advantages, order, mb);
    for (int64_t start = 0; start < B; start += mb) {
      int64_t n = std::min<int64_t>(mb, B - start);
      learner::MinibatchStats l = m.gradient.Compute(
          m.flat.data_ptr<float>(), rows.packed.data(), rows.masks.data(), order.data() + start,
          static_cast<int>(n), coef, m.flat_grad.data_ptr<float>(),
          moments.empty() ? nullptr : moments.data() + 2 * (start / mb));
      // every rank decides on the early stop from the same, all-reduced KL
      m.ReduceGradient(static_cast<int>(n),
                       {&l.approx_kl, &l.policy, &l.value, &l.entropy, &l.clip_fraction});
      kl_sum += l.approx_kl;
      if (c.target_kl > 0 && l.approx_kl > 1.5 * c.target_kl) {
        keep_training = false;
        break;
      }
      m.ApplyGradient(lr);
      pg_sum += l.policy;
      vf_sum += l.value;
      ent_sum += l.entropy;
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
  if (!m.group) {
    torch::Tensor all_rows = torch::from_blob(rows.packed.data(), {B, W}, torch::kFloat);
    torch::Tensor all_ret = all_rows.select(1, D + RolloutRows::kReturn);
    torch::Tensor all_values = all_rows.select(1, D + RolloutRows::kValue);
    torch::Tensor var_y = all_ret.var();
    out.explained_variance =
        var_y.item<double>() == 0 ? 0 : 1 - ((all_ret - all_values).var() / var_y).item<double>();
  } else {
    // over all ranks' rows: n and the sums of y, y^2, e, e^2 (y the return, e its residual)
    double s[5] = {double(B), 0, 0, 0, 0};
    for (int64_t i = 0; i < B; ++i) {
      const float* row = rows.packed.data() + i * W + D;
      const double y = row[RolloutRows::kReturn], e = y - row[RolloutRows::kValue];
      s[1] += y, s[2] += y * y, s[3] += e, s[4] += e * e;
    }
    m.group->AllReduceSum(s, 5);
    auto var = [&](double sum, double sq) { return (sq - sum * sum / s[0]) / (s[0] - 1); };
    const double var_y = var(s[1], s[2]);
    out.explained_variance = var_y == 0 ? 0 : 1 - var(s[3], s[4]) / var_y;
  }
  out.update_s = Now() - t0;
  return out;
}

void PpoTrainer::Predict(const float* obs, const uint8_t* mask, int n, int* actions) const {
  const Impl& m = *impl_;
  std::vector<float> logits(m.n_actions);
  for (int i = 0; i < n; ++i) {
    learner::ForwardRow(m.spec, m.spec.actor, m.flat.data_ptr<float>(), obs + size_t(i) * m.obs_dim,
                        logits.data());
    actions[i] =
        learner::RowDistribution(logits.data(), mask + size_t(i) * m.n_actions, m.n_actions).Mode();
  }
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

namespace {

// data-parallel checkpoints: what each rank adds, its environments' part in global order
struct EnvPart {
  std::vector<int64_t> rng_words, starts;
  std::vector<std::string> states;
};

std::string ToBytes(const EnvPart& p) {
  ByteWriter w;
  w.PutVector(p.rng_words);
  w.PutVector(p.starts);
  w.Put<uint64_t>(p.states.size());
  for (const std::string& e : p.states) w.PutVector(std::vector<char>(e.begin(), e.end()));
  return w.bytes();
}

void Append(const std::string& bytes, EnvPart* p) {
  ByteReader in(bytes, "a rank's checkpoint part");
  for (int64_t v : in.GetVector<int64_t>()) p->rng_words.push_back(v);
  for (int64_t v : in.GetVector<int64_t>()) p->starts.push_back(v);
  const uint64_t n = in.Get<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    std::vector<char> e = in.GetVector<char>();
    p->states.emplace_back(e.begin(), e.end());
  }
  if (!in.done()) in.Fail();
}

}  // namespace

void PpoTrainer::Save(const std::string& path, const BatchEnv* env,
                      const std::string& run_state) const {
  const Impl& m = *impl_;
  auto words = [](const Rng& r) {
    std::array<uint64_t, 4> s = r.state();
    return std::vector<int64_t>(s.begin(), s.end());
  };
  EnvPart part;
  for (const Rng& r : m.env_rngs) {
    for (int64_t w : words(r)) part.rng_words.push_back(w);
  }
  part.starts.assign(m.last_episode_starts.begin(), m.last_episode_starts.end());
  if (env) part.states = env->SaveState();
  if (m.group) {
    // every rank's environments, in rank (= global) order; rank 0 alone writes
    const std::vector<std::string> parts = m.group->Gather(ToBytes(part));
    if (m.group->rank() != 0) return;
    part = EnvPart();
    for (const std::string& p : parts) Append(p, &part);
  }
  torch::serialize::OutputArchive a;
  a.write("meta", torch::tensor({kCheckpointVersion, int64_t(m.obs_dim), int64_t(m.n_actions),
                                 int64_t(m.cfg.hidden)}));
  a.write("obs_layout", Bytes(m.obs_layout));
  a.write("net_depth", torch::tensor({int64_t(m.cfg.depth)}));
  a.write("net_activation", Bytes(ActivationName(m.cfg.activation)));
  torch::serialize::OutputArchive model;
  m.net->save(model);
  a.write("model", model);
  a.write("adam_m", m.adam_m);
  a.write("adam_v", m.adam_v);
  a.write("adam_step", torch::tensor({m.adam_step}));
  a.write("rng", torch::tensor(words(m.rng)));
  const std::vector<int64_t>& env_words = part.rng_words;
  a.write("env_rngs", torch::tensor(env_words.empty() ? std::vector<int64_t>{} : env_words));
  a.write("progress", torch::tensor({int64_t(m.timesteps), int64_t(m.updates)}));
  const std::vector<int64_t>& starts = part.starts;
  a.write("last_episode_starts", torch::tensor(starts.empty() ? std::vector<int64_t>{} : starts));
  const std::vector<std::string>& env_state = part.states;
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
  int64_t version = 1;
};

std::string ReadCheckpointFile(const std::string& path) {
  try {
    return ReadFile(path, "checkpoint");
  } catch (const IoError& e) {
    throw CheckpointError(e.what());
  }
}

// checks the envelope's checksum of checkpoint `file` (read from `path`) and opens the archive
// inside
OpenedCheckpoint OpenCheckpoint(const std::string& path, std::string file) {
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
    out.version = format[1].item<int64_t>();
    if (out.version < 2 || out.version > kCheckpointVersion) {
      throw CheckpointError(path + ": checkpoint version " +
                            std::to_string(format[1].item<int64_t>()) +
                            " not supported (this build reads versions 1 to " +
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

// checks the metadata and the observation layout, and, with `want`, the network's shape; returns
// the network's shape the checkpoint was trained with (before depth and activation were
// recorded, every network had 2 tanh layers)
NetworkShape CheckShape(const std::string& path, torch::serialize::InputArchive& a, int obs_dim,
                        int n_actions, const NetworkShape* want, const std::string& obs_layout) {
  const int hidden = want ? want->hidden : 0;
  torch::Tensor meta;
  if (!a.try_read("meta", meta) || meta.scalar_type() != torch::kLong || meta.dim() != 1) {
    throw CheckpointError(path + ": not a HRC Twin checkpoint (no metadata)");
  }
  auto v = meta.accessor<int64_t, 1>();
  if (meta.numel() != 4 || v[0] < 1 || v[0] > kCheckpointVersion) {
    throw CheckpointError(path + ": checkpoint version not supported");
  }
  // checkpoints from before perception modes were trained on the oracle layout
  torch::Tensor layout_bytes;
  const std::string layout = a.try_read("obs_layout", layout_bytes)
                                 ? FromBytes(path, "observation layout", layout_bytes)
                                 : std::string("oracle");
  if (layout != obs_layout) {
    throw CheckpointError(path + ": trained on observation layout '" + layout + "' (" +
                          std::to_string(v[1]) + " floats), this run uses '" + obs_layout + "' (" +
                          std::to_string(obs_dim) + " floats); set perception.mode=" + layout +
                          " to run it");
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
  NetworkShape shape;
  shape.hidden = static_cast<int>(v[3]);
  torch::Tensor depth, activation;
  if (a.try_read("net_depth", depth)) {
    if (depth.numel() != 1 || depth.scalar_type() != torch::kLong || depth.item<int64_t>() < 1 ||
        depth.item<int64_t>() > 64) {
      throw CheckpointError(path + ": checkpoint has no valid network depth");
    }
    shape.depth = static_cast<int>(depth.item<int64_t>());
  }
  if (a.try_read("net_activation", activation)) {
    const std::string name = FromBytes(path, "network activation", activation);
    if (!ActivationFromName(name, &shape.activation)) {
      throw CheckpointError(path + ": checkpoint has an unknown activation '" + name + "'");
    }
  }
  if (want && (shape.depth != want->depth || shape.activation != want->activation)) {
    throw CheckpointError(path + ": checkpoint has " + std::to_string(shape.depth) + " " +
                          ActivationName(shape.activation) + " layers per head; expected " +
                          std::to_string(want->depth) + " " + ActivationName(want->activation));
  }
  return shape;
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

namespace {

OpenedCheckpoint OpenCheckpoint(const std::string& path) {
  return OpenCheckpoint(path, ReadCheckpointFile(path));
}

// data-parallel: keeps this rank's slice [first, first + n) of the global `items`; throws
// CheckpointError naming `path` if they are not `world` slices of n
template <typename T>
void KeepSlice(const std::string& path, const char* what, int first, int n, int world,
               std::vector<T>* items) {
  if (items->size() != size_t(n) * world) {
    throw CheckpointError(path + ": holds " + std::to_string(items->size()) + " " + what +
                          " but this run has " + std::to_string(world) + " ranks x " +
                          std::to_string(n) + " environments");
  }
  *items = std::vector<T>(items->begin() + first, items->begin() + first + n);
}

}  // namespace

std::string PpoTrainer::Load(const std::string& path, BatchEnv* env) {
  Impl& m = *impl_;
  // data-parallel: rank 0 reads the file and sends it to the others
  OpenedCheckpoint opened =
      m.group
          ? OpenCheckpoint(path, FromRankZero(*m.group, [&] { return ReadCheckpointFile(path); }))
          : OpenCheckpoint(path);
  torch::serialize::InputArchive& a = opened.archive;
  const NetworkShape want = ShapeOf(m.cfg);
  CheckShape(path, a, m.obs_dim, m.n_actions, &want, m.obs_layout);
  if (opened.legacy && env) {
    throw CheckpointError(path +
                          ": written by an older version (no checksum, no environment "
                          "snapshots); it can be evaluated but not resumed");
  }
  if (opened.version < kCheckpointVersion && env) {
    throw CheckpointError(path + ": written by checkpoint version " +
                          std::to_string(opened.version) +
                          " (another optimizer layout); it can be evaluated but not resumed");
  }
  std::string run_state;
  try {
    torch::serialize::InputArchive model;
    a.read("model", model);
    m.net->load(model);
    CheckFinite(path, m.net);
    m.Flatten();  // loading replaced the parameters' storage
    if (opened.version >= 3) {
      torch::Tensor adam_m, adam_v, adam_step, env_rngs;
      a.read("adam_m", adam_m);
      a.read("adam_v", adam_v);
      a.read("adam_step", adam_step);
      a.read("env_rngs", env_rngs);
      if (adam_m.sizes() != m.flat.sizes() || adam_v.sizes() != m.flat.sizes() ||
          env_rngs.numel() % 4 != 0) {
        throw CheckpointError(path + ": optimizer state of another shape");
      }
      m.adam_m = adam_m.clone();
      m.adam_v = adam_v.clone();
      m.adam_step = adam_step[0].item<int64_t>();
      m.env_rngs.clear();
      for (int64_t k = 0; k < env_rngs.numel(); k += 4) {
        std::array<uint64_t, 4> s;
        for (int j = 0; j < 4; ++j) s[j] = static_cast<uint64_t>(env_rngs[k + j].item<int64_t>());
        m.env_rngs.emplace_back();
        m.env_rngs.back().set_state(s);
      }
    }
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
      if (m.group) {
        const int N = env->num_envs(), W = m.world();
        KeepSlice(path, "environments", m.first_env, N, W, &env_state);
        KeepSlice(path, "sampling streams", m.first_env, N, W, &m.env_rngs);
        KeepSlice(path, "episode flags", m.first_env, N, W, &m.last_episode_starts);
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

UpdateFloor MeasureUpdateFloor(const LearnerConfig& config, int obs_dim, int num_actions,
                               double seconds) {
  UpdateFloor out;
  out.flops_per_sample = 3 * 2 * SpecFor(obs_dim, num_actions, ShapeOf(config)).macs();
  // the first layer's product on a minibatch, as the update runs it
  const int n = config.batch_size, h = config.hidden;
  learner::RowMatrix x = learner::RowMatrix::Random(n, obs_dim);
  learner::RowMatrix w = learner::RowMatrix::Random(h, obs_dim), y(n, h);
  long reps = 0;
  const double t0 = Now();
  double t = t0;
  while (t - t0 < seconds) {
    for (int i = 0; i < 100; ++i) {
      y.noalias() = x * w.transpose();
      x(0, 0) += 1e-9f * y(0, 0);  // keeps the products from being optimized away
    }
    reps += 100;
    t = Now();
  }
  out.gemm_gflops = 2.0 * n * obs_dim * h * reps / (t - t0) / 1e9;
  return out;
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
  if (KindOfPath(path) == PathKind::kFolder) return (std::filesystem::path(path) / "checkpoint.pt");
  return path;
}

namespace {

// acts with the most likely valid action of a trained actor, or samples it, through the same
// row forward pass as collection
class TrainedPolicy : public Policy {
 public:
  TrainedPolicy(std::shared_ptr<const learner::NetworkSpec> spec,
                std::shared_ptr<const std::vector<float>> params, bool sample)
      : spec_(std::move(spec)), params_(std::move(params)), sample_(sample) {}
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override {
    (void)env;
    const learner::RowDistribution dist = Distribution(obs, mask);
    if (!sample_) return dist.Mode();
    // inverse CDF over the valid actions only, so a masked action is never returned
    double total = 0;
    for (int a = 0; a < kNumActions; ++a) total += mask[a] ? dist.probs[a] : 0;
    double u = rng_.Uniform() * total, c = 0;
    int last = -1;
    for (int a = 0; a < kNumActions; ++a) {
      if (!mask[a]) continue;
      last = a;
      c += dist.probs[a];
      if (u < c) return a;
    }
    return last;
  }
  std::optional<PolicyOutput> Evaluate(const Observation& obs, const ActionMask& mask) override {
    const learner::RowDistribution dist = Distribution(obs, mask);
    PolicyOutput out;
    out.action = dist.Mode();
    for (int a = 0; a < kNumActions; ++a) out.probabilities[a] = mask[a] ? dist.probs[a] : 0;
    out.value = *Value(obs);
    return out;
  }
  void Reset(uint64_t seed) override { rng_.Seed(seed ^ 0x5a3b1e5eedULL); }
  std::optional<double> Value(const Observation& obs) override {
    float v;
    learner::ForwardRow(*spec_, spec_->critic, params_->data(), obs.data(), &v);
    return v;
  }

 private:
  // the masked action distribution of `obs`
  learner::RowDistribution Distribution(const Observation& obs, const ActionMask& mask) const {
    float logits[kNumActions];
    learner::ForwardRow(*spec_, spec_->actor, params_->data(), obs.data(), logits);
    uint8_t m[kNumActions];
    for (int a = 0; a < kNumActions; ++a) m[a] = mask[a];
    return learner::RowDistribution(logits, m, kNumActions);
  }

  std::shared_ptr<const learner::NetworkSpec> spec_;
  std::shared_ptr<const std::vector<float>> params_;
  bool sample_;
  Rng rng_;
};

}  // namespace

std::function<std::unique_ptr<Policy>()> TrainedPolicyFactory(const std::string& path,
                                                              bool sample_actions,
                                                              PerceptionMode mode) {
  const std::string file = CheckpointPath(path);
  OpenedCheckpoint opened = OpenCheckpoint(file);
  const int obs_dim = ObsDim(mode);
  const NetworkShape shape =
      CheckShape(file, opened.archive, obs_dim, kNumActions, nullptr, ObservationLayoutName(mode));
  auto spec = std::make_shared<const learner::NetworkSpec>(SpecFor(obs_dim, kNumActions, shape));
  auto params = std::make_shared<std::vector<float>>();
  try {
    torch::set_num_threads(1);
    learner::ActorCritic net(*spec);
    torch::serialize::InputArchive model;
    opened.archive.read("model", model);
    net->load(model);
    CheckFinite(file, net);
    for (const torch::Tensor& p : net->parameters()) {
      torch::Tensor f = p.detach().flatten().contiguous();
      params->insert(params->end(), f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
    }
  } catch (const c10::Error&) {
    throw CheckpointError(file + ": checkpoint model does not load");
  }
  std::shared_ptr<const std::vector<float>> weights = std::move(params);
  return [spec, weights, sample_actions] {
    return std::make_unique<TrainedPolicy>(spec, weights, sample_actions);
  };
}

}  // namespace hrc
