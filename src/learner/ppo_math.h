// Masked-PPO math in libtorch, numerically as sb3-contrib MaskablePPO. Internal to the learner:
// the only header besides the learner's sources that includes torch.
#ifndef HRC_SRC_LEARNER_PPO_MATH_H_
#define HRC_SRC_LEARNER_PPO_MATH_H_

#include <torch/torch.h>

#include "network.h"

namespace hrc::learner {

// The logit given to invalid actions (sb3-contrib's HUGE_NEG).
constexpr double kMaskedLogit = -1e8;

// A categorical distribution over valid actions only. `logits` [B, A], `mask` bool [B, A].
struct MaskedCategorical {
  MaskedCategorical(const torch::Tensor& logits, const torch::Tensor& mask)
      : mask(mask.to(torch::kBool)) {
    torch::Tensor masked = torch::where(this->mask, logits, torch::full_like(logits, kMaskedLogit));
    log_probs = masked - masked.logsumexp(-1, true);  // normalized, as torch Categorical
    probs = log_probs.exp();
  }

  // Returns log pi(a) for `actions` [B] (int64).
  torch::Tensor LogProb(const torch::Tensor& actions) const {
    return log_probs.gather(-1, actions.unsqueeze(-1)).squeeze(-1);
  }

  // Returns the entropy over valid actions only [B].
  torch::Tensor Entropy() const {
    torch::Tensor p_log_p = torch::where(mask, log_probs * probs, torch::zeros_like(probs));
    return -p_log_p.sum(-1);
  }

  // Returns the most likely valid action [B].
  torch::Tensor Mode() const { return probs.argmax(-1); }

  torch::Tensor mask, log_probs, probs;
};

// The losses of one PPO minibatch.
struct PpoLosses {
  torch::Tensor policy, value, entropy, total;
  double clip_fraction = 0, approx_kl = 0;
};

// Computes the clipped surrogate, value and entropy losses as MaskablePPO.train() does.
// `advantages` must already be normalized if wanted. clip_range_vf <= 0 disables value clipping.
inline PpoLosses ComputePpoLosses(const torch::Tensor& log_prob, const torch::Tensor& old_log_prob,
                                  const torch::Tensor& advantages, const torch::Tensor& values,
                                  const torch::Tensor& old_values, const torch::Tensor& returns,
                                  const torch::Tensor& entropy, double clip_range,
                                  double clip_range_vf, double ent_coef, double vf_coef) {
  PpoLosses l;
  torch::Tensor ratio = (log_prob - old_log_prob).exp();
  torch::Tensor s1 = advantages * ratio;
  torch::Tensor s2 = advantages * ratio.clamp(1 - clip_range, 1 + clip_range);
  l.policy = -torch::min(s1, s2).mean();
  torch::Tensor v = values;
  if (clip_range_vf > 0)
    v = old_values + (values - old_values).clamp(-clip_range_vf, clip_range_vf);
  l.value = torch::mse_loss(returns, v);
  l.entropy = -entropy.mean();
  l.total = l.policy + ent_coef * l.entropy + vf_coef * l.value;
  {
    torch::NoGradGuard no_grad;
    l.clip_fraction = ((ratio - 1).abs() > clip_range).to(torch::kFloat).mean().item<double>();
    torch::Tensor log_ratio = log_prob - old_log_prob;
    l.approx_kl = ((log_ratio.exp() - 1) - log_ratio).mean().item<double>();
  }
  return l;
}

// The actor-critic of a NetworkSpec as a torch module: the checkpoint format (its parameters'
// names: pi1, pi2, ..., pi_out, vf1, ..., vf_out) and the autograd oracle of the tests. Its
// parameters() are in the spec's flat order. sb3's orthogonal init: gain sqrt(2) for hidden
// layers, 0.01 for the action head, 1 for the value head; zero biases (drawn in the order
// MaskablePPO's separate actor and critic MLPs draw them).
struct ActorCriticImpl : torch::nn::Module {
  explicit ActorCriticImpl(const NetworkSpec& spec) : spec(spec) {
    for (const Head* h : {&spec.actor, &spec.critic}) {
      std::vector<torch::nn::Linear>& heads = h == &spec.actor ? actor : critic;
      for (size_t j = 0; j < h->layers.size(); ++j) {
        const DenseLayer& l = h->layers[j];
        const std::string name =
            h->prefix + (l.activated ? std::to_string(j + 1) : std::string("_out"));
        heads.push_back(register_module(name, torch::nn::Linear(l.in, l.out)));
      }
      if (!h->columns.empty()) {
        (h == &spec.actor ? actor_columns : critic_columns) =
            torch::tensor(std::vector<int64_t>(h->columns.begin(), h->columns.end()));
      }
    }
    torch::NoGradGuard no_grad;
    for (bool output : {false, true}) {
      for (std::vector<torch::nn::Linear>* heads : {&actor, &critic}) {
        const Head& h = heads == &actor ? spec.actor : spec.critic;
        for (size_t j = 0; j < heads->size(); ++j) {
          if (h.layers[j].activated == output) continue;
          torch::nn::init::orthogonal_((*heads)[j]->weight, h.layers[j].init_gain);
          torch::nn::init::zeros_((*heads)[j]->bias);
        }
      }
    }
  }
  torch::Tensor Logits(const torch::Tensor& input) { return Run(actor, actor_columns, input); }
  torch::Tensor Value(const torch::Tensor& input) {
    return Run(critic, critic_columns, input).squeeze(-1);
  }

  NetworkSpec spec;
  std::vector<torch::nn::Linear> actor, critic;
  torch::Tensor actor_columns, critic_columns;  // undefined: all columns

 private:
  torch::Tensor Run(std::vector<torch::nn::Linear>& layers, const torch::Tensor& columns,
                    const torch::Tensor& input) {
    torch::Tensor x = columns.defined() ? input.index_select(-1, columns) : input;
    for (size_t j = 0; j < layers.size(); ++j) {
      x = layers[j](x);
      if (j + 1 < layers.size()) {
        x = spec.activation == Activation::kTanh ? torch::tanh(x) : torch::relu(x);
      }
    }
    return x;
  }
};
TORCH_MODULE(ActorCritic);

}  // namespace hrc::learner

#endif  // HRC_SRC_LEARNER_PPO_MATH_H_
