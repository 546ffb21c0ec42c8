// Masked-PPO math in libtorch, numerically as sb3-contrib MaskablePPO. Internal to the learner:
// the only header besides the learner's sources that includes torch.
#ifndef HRC_SRC_LEARNER_PPO_MATH_H_
#define HRC_SRC_LEARNER_PPO_MATH_H_

#include <torch/torch.h>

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

// Separate actor and critic MLPs (2 tanh hidden layers each) with sb3's orthogonal init:
// gain sqrt(2) for hidden layers, 0.01 for the action head, 1 for the value head; zero biases.
struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(int obs_dim, int n_actions, int hidden)
      : pi1(register_module("pi1", torch::nn::Linear(obs_dim, hidden))),
        pi2(register_module("pi2", torch::nn::Linear(hidden, hidden))),
        pi_out(register_module("pi_out", torch::nn::Linear(hidden, n_actions))),
        vf1(register_module("vf1", torch::nn::Linear(obs_dim, hidden))),
        vf2(register_module("vf2", torch::nn::Linear(hidden, hidden))),
        vf_out(register_module("vf_out", torch::nn::Linear(hidden, 1))) {
    torch::NoGradGuard no_grad;
    const double root2 = std::sqrt(2.0);
    for (auto* layer : {&pi1, &pi2, &vf1, &vf2}) {
      torch::nn::init::orthogonal_((*layer)->weight, root2);
      torch::nn::init::zeros_((*layer)->bias);
    }
    torch::nn::init::orthogonal_(pi_out->weight, 0.01);
    torch::nn::init::zeros_(pi_out->bias);
    torch::nn::init::orthogonal_(vf_out->weight, 1.0);
    torch::nn::init::zeros_(vf_out->bias);
  }
  torch::Tensor Logits(const torch::Tensor& obs) {
    return pi_out(torch::tanh(pi2(torch::tanh(pi1(obs)))));
  }
  torch::Tensor Value(const torch::Tensor& obs) {
    return vf_out(torch::tanh(vf2(torch::tanh(vf1(obs))))).squeeze(-1);
  }
  torch::nn::Linear pi1, pi2, pi_out, vf1, vf2, vf_out;
};
TORCH_MODULE(ActorCritic);

}  // namespace hrc::learner

#endif  // HRC_SRC_LEARNER_PPO_MATH_H_
