// The policy of a trained checkpoint, as evaluation, rendering and serving act with it: the
// network's row forward pass on the checkpoint's parameters (torch-free).
#include <memory>
#include <vector>

#include "hrc/env/observation.h"
#include "hrc/learner/ppo.h"
#include "network.h"

namespace hrc {
namespace {

// acts with the most likely valid action of a trained actor, or samples it, through the same
// row forward pass as collection
class TrainedPolicy : public Policy {
 public:
  TrainedPolicy(std::shared_ptr<const learner::NetworkSpec> spec,
                std::shared_ptr<const std::vector<float>> params, bool sample)
      : spec_(std::move(spec)),
        params_(std::move(params)),
        sample_(sample),
        has_value_(!spec_->critic_reads_more()) {}
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override {
    (void)env;
    const learner::RowDistribution dist = Distribution(obs, mask);
    if (!sample_) return dist.Mode();
    // inverse CDF over the valid actions only, so a masked action is never returned
    double total = 0;
    const int n = spec_->num_actions;
    for (int a = 0; a < n; ++a) total += mask[a] ? dist.probs[a] : 0;
    double u = rng_.Uniform() * total, c = 0;
    int last = -1;
    for (int a = 0; a < n; ++a) {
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
    for (int a = 0; a < spec_->num_actions; ++a) {
      out.probabilities[a] = mask[a] ? dist.probs[a] : 0;
    }
    out.value = Value(obs);
    return out;
  }
  void Reset(uint64_t seed) override { rng_.Seed(seed ^ 0x5a3b1e5eedULL); }
  std::optional<double> Value(const Observation& obs) override {
    if (!has_value_) return std::nullopt;  // the critic needs the oracle fields
    float v;
    learner::ForwardRow(*spec_, spec_->critic, params_->data(), obs.data(), &v);
    return v;
  }

 private:
  // the masked action distribution of `obs`
  learner::RowDistribution Distribution(const Observation& obs, const ActionMask& mask) const {
    float logits[kMaxActions];
    learner::ForwardRow(*spec_, spec_->actor, params_->data(), obs.data(), logits);
    uint8_t m[kMaxActions];
    const int n = spec_->num_actions;
    for (int a = 0; a < n; ++a) m[a] = mask[a];
    return learner::RowDistribution(logits, m, n);
  }

  std::shared_ptr<const learner::NetworkSpec> spec_;
  std::shared_ptr<const std::vector<float>> params_;
  bool sample_;
  bool has_value_;  // false: the critic read the oracle fields, which a deployed actor lacks
  Rng rng_;
};

}  // namespace

std::function<std::unique_ptr<Policy>()> TrainedPolicyFactory(const std::string& path,
                                                              bool sample_actions,
                                                              PerceptionMode mode, LeaveModel leave,
                                                              std::shared_ptr<const Cell> cell) {
  if (!cell) cell = DefaultCell();
  learner::TrainedNetwork net =
      learner::ReadTrainedNetwork(CheckpointPath(path), mode, leave, *cell);
  auto spec = std::make_shared<const learner::NetworkSpec>(std::move(net.spec));
  auto params = std::make_shared<const std::vector<float>>(std::move(net.params));
  return [spec, params, sample_actions] {
    return std::make_unique<TrainedPolicy>(spec, params, sample_actions);
  };
}

namespace {
ExportedHead ExportHead(const learner::Head& h, const std::vector<float>& params) {
  ExportedHead out;
  out.columns = h.columns;
  for (const learner::DenseLayer& l : h.layers) {
    ExportedLayer e;
    e.in = l.in, e.out = l.out, e.activated = l.activated;
    const float* w = params.data() + l.offset;
    e.weight.assign(w, w + int64_t(l.in) * l.out);
    e.bias.assign(w + int64_t(l.in) * l.out, w + int64_t(l.in) * l.out + l.out);
    out.layers.push_back(std::move(e));
  }
  return out;
}
}  // namespace

ExportedNetwork ExportNetwork(const std::string& path, PerceptionMode mode, LeaveModel leave,
                              std::shared_ptr<const Cell> cell) {
  if (!cell) cell = DefaultCell();
  learner::TrainedNetwork net =
      learner::ReadTrainedNetwork(CheckpointPath(path), mode, leave, *cell);
  ExportedNetwork out;
  out.obs_dim = ObsDim(*cell, mode);
  out.num_actions = net.spec.num_actions;
  out.activation = ActivationName(net.spec.activation);
  out.layout = ObservationLayoutName(mode, leave);
  out.cell = cell->name();
  out.actor = ExportHead(net.spec.actor, net.params);
  out.has_critic = !net.spec.critic_reads_more();
  if (out.has_critic) out.critic = ExportHead(net.spec.critic, net.params);
  return out;
}

}  // namespace hrc
