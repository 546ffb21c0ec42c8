// The trainer's state (PpoTrainer::Impl), shared by the trainer's sources: ppo.cc (rollouts and
// updates) and checkpoint.cc (the checkpoint format). Internal to the learner; includes torch.
#ifndef HRC_SRC_LEARNER_TRAINER_IMPL_H_
#define HRC_SRC_LEARNER_TRAINER_IMPL_H_

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "hrc/base/rng.h"
#include "hrc/learner/distributed.h"
#include "hrc/learner/ppo.h"
#include "network.h"
#include "ppo_grad.h"
#include "ppo_math.h"

namespace hrc {

struct RolloutRows;

struct PpoTrainer::Impl {
  LearnerConfig cfg;
  int obs_dim, n_actions;  // obs_dim: the actor's observation; rows are spec.input_dim wide
  std::string obs_layout;  // the observation layout's name, recorded in checkpoints
  // the cell the environments model (its name and description digest), recorded in checkpoints
  std::string cell_name = DefaultCell()->name(), cell_digest = DefaultCell()->digest();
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
        spec(learner::SpecFor(obs, actions, learner::ShapeOf(c))),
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
    if (env->obs_dim() != spec.input_dim || env->num_actions() != n_actions) {
      throw std::invalid_argument("PpoTrainer: environment rows of " +
                                  std::to_string(env->obs_dim()) + " floats, the network reads " +
                                  std::to_string(spec.input_dim));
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

  // One epoch of the update, the one minibatch loop of imitation and PPO: `B` rows (packed as
  // rollout rows, with their masks) in minibatches of this rank's share of learner.batch_size,
  // in a fresh order drawn from the trainer's stream; with `advantages` (PPO) the minibatches'
  // advantage moments are all ranks'. Each minibatch's gradient and statistics are all-reduced
  // over the ranks, then `take(stats)` says whether to apply the gradient (Adam at `lr`) and go
  // on: false ends the epoch without applying it. Returns false if it was ended so.
  template <typename Take>
  bool Epoch(const float* rows, const uint8_t* masks, int64_t B,
             const learner::PpoCoefficients& coef, double lr, const std::vector<float>* advantages,
             Take take) {
    const int64_t mb = cfg.batch_size / world();
    order.resize(B);
    for (int64_t i = 0; i < B; ++i) order[i] = i;
    for (int64_t i = B - 1; i > 0; --i) std::swap(order[i], order[rng.Next() % (i + 1)]);
    const std::vector<double> moments =
        advantages ? AdvantageMoments(*advantages, order, mb) : std::vector<double>();
    for (int64_t start = 0; start < B; start += mb) {
      const int n = static_cast<int>(std::min<int64_t>(mb, B - start));
      learner::MinibatchStats l =
          gradient.Compute(flat.data_ptr<float>(), rows, masks, order.data() + start, n, coef,
                           flat_grad.data_ptr<float>(),
                           moments.empty() ? nullptr : moments.data() + 2 * (start / mb));
      // every rank decides from the same, all-reduced statistics (PPO's early stop on the KL)
      ReduceGradient(
          n, {&l.approx_kl, &l.policy, &l.value, &l.entropy, &l.clip_fraction, &l.agreement});
      if (!take(l)) return false;
      ApplyGradient(lr);
    }
    return true;
  }
  std::vector<int64_t> order;  // the epoch's order of the rows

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

}  // namespace hrc

#endif  // HRC_SRC_LEARNER_TRAINER_IMPL_H_
