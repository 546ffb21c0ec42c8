// Masked-PPO math against hand-computed values (the one test file that includes torch).
#include "../src/learner/ppo_math.h"

#include <gtest/gtest.h>

#include <cmath>

#include "hrc/base/rng.h"
#include "hrc/env/observation.h"
#include "palletizing.h"

namespace hrc::learner {
namespace {

torch::Tensor Row(std::vector<float> v) { return torch::tensor(v).unsqueeze(0); }

TEST(MaskedCategoricalTest, LogProbAndEntropyOverValidActions) {
  MaskedCategorical d(Row({1, 2, 3}), torch::tensor({true, false, true}).unsqueeze(0));
  // valid logits 1 and 3: lse = 3 + log(1 + e^-2)
  const double lse = 3 + std::log1p(std::exp(-2.0));
  EXPECT_NEAR(d.LogProb(torch::tensor({int64_t(0)})).item<float>(), 1 - lse, 1e-5);
  EXPECT_NEAR(d.LogProb(torch::tensor({int64_t(2)})).item<float>(), 3 - lse, 1e-5);
  EXPECT_EQ(d.probs[0][1].item<float>(), 0.0f);  // a masked action has probability 0
  const double p0 = std::exp(1 - lse), p2 = std::exp(3 - lse);
  EXPECT_NEAR(d.Entropy().item<float>(), -(p0 * (1 - lse) + p2 * (3 - lse)), 1e-5);
  EXPECT_EQ(d.Mode().item<int64_t>(), 2);
}

TEST(MaskedCategoricalTest, SingleValidAction) {
  MaskedCategorical d(Row({5, -2, 0.5}), torch::tensor({false, true, false}).unsqueeze(0));
  EXPECT_NEAR(d.LogProb(torch::tensor({int64_t(1)})).item<float>(), 0, 1e-6);
  EXPECT_NEAR(d.Entropy().item<float>(), 0, 1e-6);
  EXPECT_EQ(d.Mode().item<int64_t>(), 1);  // although logit 5 is larger
  EXPECT_FLOAT_EQ(d.probs[0][1].item<float>(), 1.0f);
}

TEST(MaskedCategoricalTest, UnmaskedMatchesSoftmaxEntropy) {
  MaskedCategorical d(Row({0, 0, 0, 0}), torch::ones({1, 4}, torch::kBool));
  EXPECT_NEAR(d.Entropy().item<float>(), std::log(4.0), 1e-6);
}

TEST(MaskedCategoricalTest, SamplingFollowsMaskedProbabilities) {
  MaskedCategorical d(Row({0, std::log(3.0f), 10}),
                      torch::tensor({true, true, false}).unsqueeze(0));
  torch::Tensor p = d.probs.to(torch::kDouble).contiguous();
  Rng rng(4);
  int count[3] = {};
  for (int i = 0; i < 40000; ++i) ++count[rng.Categorical(p.data_ptr<double>(), 3)];
  EXPECT_EQ(count[2], 0);
  EXPECT_NEAR(count[1] / 40000.0, 0.75, 0.01);
}

TEST(PpoLossTest, ClippedSurrogateValueAndEntropyMatchHandComputation) {
  torch::Tensor logp = torch::tensor({std::log(1.5f), std::log(0.5f)});
  torch::Tensor old_logp = torch::zeros({2});
  torch::Tensor adv = torch::tensor({1.0f, -1.0f});
  torch::Tensor values = torch::tensor({1.0f, 2.0f});
  torch::Tensor old_values = torch::tensor({0.8f, 2.5f});
  torch::Tensor returns = torch::tensor({1.5f, 1.0f});
  torch::Tensor entropy = torch::tensor({0.5f, 0.7f});
  PpoLosses l = ComputePpoLosses(logp, old_logp, adv, values, old_values, returns, entropy, 0.2,
                                 0.0, 0.01, 0.5);
  // ratios 1.5, 0.5 clip to 1.2, 0.8: min(1.5, 1.2) = 1.2, min(-0.5, -0.8) = -0.8; mean 0.2
  EXPECT_NEAR(l.policy.item<float>(), -0.2, 1e-6);
  EXPECT_NEAR(l.value.item<float>(), (0.25 + 1.0) / 2, 1e-6);
  EXPECT_NEAR(l.entropy.item<float>(), -0.6, 1e-6);
  EXPECT_NEAR(l.total.item<float>(), -0.2 - 0.006 + 0.3125, 1e-6);
  EXPECT_DOUBLE_EQ(l.clip_fraction, 1.0);
  EXPECT_NEAR(l.approx_kl, ((0.5 - std::log(1.5)) + (-0.5 - std::log(0.5))) / 2, 1e-6);
  // value clipping at 0.1: predictions 0.9, 2.4
  PpoLosses c = ComputePpoLosses(logp, old_logp, adv, values, old_values, returns, entropy, 0.2,
                                 0.1, 0.01, 0.5);
  EXPECT_NEAR(c.value.item<float>(), (0.36 + 1.96) / 2, 1e-5);
}

TEST(PpoLossTest, InsideTheClipRangeTheGradientIsTheAdvantage) {
  torch::Tensor logp = torch::tensor({0.05f}, torch::requires_grad());
  PpoLosses l =
      ComputePpoLosses(logp, torch::zeros({1}), torch::tensor({2.0f}), torch::zeros({1}),
                       torch::zeros({1}), torch::zeros({1}), torch::zeros({1}), 0.2, 0, 0, 0);
  l.policy.backward();
  // d(-A r)/d logp = -A r with r = e^0.05
  EXPECT_NEAR(logp.grad().item<float>(), -2 * std::exp(0.05), 1e-5);
}

TEST(ActorCriticTest, OrthogonalInitGainsAndShapes) {
  NetworkOptions o;
  // the palletizing cell's policy: its oracle observation and its actions
  const int obs = ObsDim(PerceptionMode::kOracle);
  o.input_dim = obs;
  o.num_actions = kNumActions;
  ActorCritic net(MakeNetworkSpec(o));
  torch::NoGradGuard no_grad;
  EXPECT_EQ(net->Logits(torch::zeros({5, obs})).sizes(), (std::vector<int64_t>{5, kNumActions}));
  EXPECT_EQ(net->Value(torch::zeros({5, obs})).sizes(), (std::vector<int64_t>{5}));
  // the action head (actions x 64) has orthogonal rows scaled by its gain 0.01: W W^T = 1e-4 I
  torch::Tensor w = net->actor.back()->weight;
  torch::Tensor g = w.matmul(w.t());
  EXPECT_TRUE(torch::allclose(g, 1e-4 * torch::eye(kNumActions), 1e-6, 1e-7));
  EXPECT_EQ(net->actor[0]->bias.abs().sum().item<float>(), 0);
}

}  // namespace
}  // namespace hrc::learner
