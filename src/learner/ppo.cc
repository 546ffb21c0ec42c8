#include "hrc/learner/ppo.h"

#include <algorithm>
#include <cmath>

#include "hrc/base/clock.h"
#include "hrc/base/file_io.h"
#include "hrc/base/rng.h"
#include "hrc/learner/distributed.h"
#include "hrc/learner/gae.h"
#include "trainer_impl.h"

namespace hrc {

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

void PpoTrainer::SetCell(const std::string& name, const std::string& digest) {
  impl_->cell_name = name;
  impl_->cell_digest = digest;
}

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
  double t0 = MonotonicSeconds();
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
  out.collect_s = MonotonicSeconds() - t0;

  // fit actor and critic over all rounds' rows
  t0 = MonotonicSeconds();
  const int64_t B = int64_t(m.imitation_masks.size()) / A;
  out.samples = B * m.world();
  learner::PpoCoefficients coef;
  coef.vf_coef = c.vf_coef;
  coef.imitation = true;
  for (int epoch = 0; epoch < c.imitation_epochs; ++epoch) {
    double pg = 0, vf = 0, agree = 0;
    int batches = 0;
    m.Epoch(m.imitation_rows.data(), m.imitation_masks.data(), B, coef, c.imitation_lr, nullptr,
            [&](const learner::MinibatchStats& l) {
              pg += l.policy;
              vf += l.value;
              agree += l.agreement;
              ++batches;
              return true;
            });
    out.policy_loss = pg / batches;
    out.value_loss = vf / batches;
    out.fitted_agreement = agree / batches;
  }
  out.fit_s = MonotonicSeconds() - t0;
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
  const int N = env->num_envs(), T = c.n_steps, D = m.spec.input_dim;
  m.Prepare(env);
  UpdateMetrics out;

  // learning rate: constant, or linear to zero over total_steps
  double lr = c.learning_rate;
  if (c.anneal_lr) lr *= std::max(0.0, 1.0 - double(m.timesteps) / c.total_steps);
  out.learning_rate = lr;

  // rollout: every environment acts with the row network in its own worker job
  double t0 = MonotonicSeconds();
  RolloutRows rows(T, N, c.gamma, m.spec, m.flat.data_ptr<float>(), m.env_rngs,
                   m.last_episode_starts);
  m.Collect(env, &rows);
  const int64_t B = int64_t(T) * N, W = D + learner::kRowExtra;
  m.timesteps += long(T) * N * m.world();
  out.collect_s = MonotonicSeconds() - t0;

  // update: n_epochs over shuffled minibatches, one gather per minibatch
  t0 = MonotonicSeconds();
  learner::PpoCoefficients coef{c.clip_range, c.clip_range_vf, c.ent_coef, c.vf_coef,
                                c.normalize_advantage};
  double pg_sum = 0, vf_sum = 0, ent_sum = 0, clip_sum = 0, kl_sum = 0;
  int batches = 0;
  bool keep_training = true;
  for (int epoch = 0; epoch < c.n_epochs && keep_training; ++epoch) {
    keep_training = m.Epoch(rows.packed.data(), rows.masks.data(), B, coef, lr, &rows.advantages,
                            [&](const learner::MinibatchStats& l) {
                              kl_sum += l.approx_kl;
                              if (c.target_kl > 0 && l.approx_kl > 1.5 * c.target_kl) return false;
                              pg_sum += l.policy;
                              vf_sum += l.value;
                              ent_sum += l.entropy;
                              clip_sum += l.clip_fraction;
                              ++batches;
                              return true;
                            });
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
  out.update_s = MonotonicSeconds() - t0;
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

}  // namespace hrc
