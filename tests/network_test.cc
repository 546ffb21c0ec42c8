// The network's description against the torch module built from it: the parameter layout and
// names the checkpoints hold, and the row forward pass that collection, evaluation and serving
// act with against torch's forward, for every kind of network.
#include "../src/learner/network.h"

#include <gtest/gtest.h>

#include "../src/learner/ppo_math.h"
#include "hrc/base/rng.h"
#include "hrc/env/observation.h"
#include "palletizing.h"

namespace hrc::learner {
namespace {

// the palletizing cell's policy: its oracle observation and its actions
const int kObs = ObsDim(PerceptionMode::kOracle);
const int kActions = kNumActions;

NetworkOptions Options(int input, std::vector<int> actor, std::vector<int> critic, Activation a,
                       std::vector<int> actor_columns = {}, std::vector<int> critic_columns = {}) {
  NetworkOptions o;
  o.input_dim = input;
  o.num_actions = kActions;
  o.actor_hidden = std::move(actor);
  o.critic_hidden = std::move(critic);
  o.activation = a;
  o.actor_columns = std::move(actor_columns);
  o.critic_columns = std::move(critic_columns);
  return o;
}

std::vector<NetworkOptions> Networks() {
  return {Options(kObs, {64, 64}, {64, 64}, Activation::kTanh),
          Options(20, {8, 8, 8}, {8, 8, 8}, Activation::kRelu),
          Options(20, {32}, {16, 8}, Activation::kTanh),
          Options(20, {16, 16}, {16, 16}, Activation::kTanh, {0, 2, 4, 6}, {}),
          Options(20, {16, 16}, {16, 16}, Activation::kRelu, {0, 1, 2, 3, 4, 10}, {5, 6, 7})};
}

TEST(NetworkSpecTest, DefaultIsTwoTanhLayersPerHeadInTorchsParameterOrder) {
  const NetworkSpec s = MakeNetworkSpec(Options(kObs, {64, 64}, {64, 64}, Activation::kTanh));
  ActorCritic net(s);
  std::vector<std::string> names;
  for (const auto& p : net->named_parameters()) names.push_back(p.key());
  // the names every checkpoint so far holds
  EXPECT_EQ(names,
            (std::vector<std::string>{"pi1.weight", "pi1.bias", "pi2.weight", "pi2.bias",
                                      "pi_out.weight", "pi_out.bias", "vf1.weight", "vf1.bias",
                                      "vf2.weight", "vf2.bias", "vf_out.weight", "vf_out.bias"}));
  // obs*64+64 + 64*64+64 + 64*actions+actions, and the critic's with one output
  EXPECT_EQ(s.size(), (kObs * 64 + 64 + 64 * 64 + 64 + 64 * kActions + kActions) +
                          (kObs * 64 + 64 + 64 * 64 + 64 + 64 * 1 + 1));
  const std::string obs = std::to_string(kObs);
  EXPECT_EQ(s.Describe(), "actor " + obs + ">64>64>" + std::to_string(kActions) + ", critic " +
                              obs + ">64>64>1 tanh");
  EXPECT_FALSE(s.critic_reads_more());
}

TEST(NetworkSpecTest, LayoutIsTheModulesParameterOrderForEveryNetwork) {
  for (const NetworkOptions& o : Networks()) {
    const NetworkSpec s = MakeNetworkSpec(o);
    ActorCritic net(s);
    std::vector<torch::Tensor> p = net->parameters();
    size_t k = 0;
    int64_t at = 0;
    for (const Head* h : {&s.actor, &s.critic}) {
      EXPECT_EQ(h->layers.front().in, h->in_dim(s.input_dim));
      for (const DenseLayer& l : h->layers) {
        ASSERT_LT(k + 1, p.size());
        EXPECT_EQ(l.offset, at) << s.Describe();
        EXPECT_EQ(p[k].size(0), l.out);
        EXPECT_EQ(p[k].size(1), l.in);
        at += p[k].numel() + p[k + 1].numel();
        k += 2;
      }
    }
    EXPECT_EQ(k, p.size());
    EXPECT_EQ(s.size(), at);
  }
}

TEST(NetworkSpecTest, AsymmetricCriticIsNamed) {
  EXPECT_TRUE(MakeNetworkSpec(Networks()[3]).critic_reads_more());  // actor 4 columns, critic all
  EXPECT_TRUE(MakeNetworkSpec(Networks()[4]).critic_reads_more());  // disjoint columns
  EXPECT_FALSE(MakeNetworkSpec(Options(20, {8}, {8}, Activation::kTanh, {0, 1, 2}, {2, 1}))
                   .critic_reads_more());
}

TEST(NetworkSpecTest, ColumnsOutsideTheRowAndEmptyLayersAreRefused) {
  EXPECT_THROW(MakeNetworkSpec(Options(20, {8}, {8}, Activation::kTanh, {0, 20})),
               std::invalid_argument);
  EXPECT_THROW(MakeNetworkSpec(Options(20, {8}, {8}, Activation::kTanh, {}, {-1})),
               std::invalid_argument);
  EXPECT_THROW(MakeNetworkSpec(Options(20, {8, 0}, {8}, Activation::kTanh)), std::invalid_argument);
}

// the row pass (collection, evaluation, serving) and the minibatch pass (the update) against
// torch's forward on the same parameters
TEST(NetworkSpecTest, RowAndMinibatchForwardEqualTorchForEveryNetwork) {
  Rng rng(5);
  for (const NetworkOptions& o : Networks()) {
    torch::manual_seed(7);
    const NetworkSpec s = MakeNetworkSpec(o);
    ActorCritic net(s);
    {
      torch::NoGradGuard no_grad;  // away from the init, so that every unit matters
      for (torch::Tensor& p : net->parameters()) p.add_(torch::randn(p.sizes()) * 0.3);
    }
    std::vector<float> params;
    for (const torch::Tensor& p : net->parameters()) {
      torch::Tensor f = p.detach().flatten().contiguous();
      params.insert(params.end(), f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
    }
    const int n = 6;
    RowMatrix rows(n, s.input_dim);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < s.input_dim; ++j) rows(i, j) = static_cast<float>(2 * rng.Uniform() - 1);
    }
    torch::NoGradGuard no_grad;
    torch::Tensor x = torch::from_blob(rows.data(), {n, s.input_dim}, torch::kFloat);
    torch::Tensor logits = net->Logits(x), value = net->Value(x);
    HeadPass actor, critic;
    actor.Forward(s, s.actor, params.data(), rows);
    critic.Forward(s, s.critic, params.data(), rows);
    for (int i = 0; i < n; ++i) {
      std::vector<float> z(s.num_actions);
      float v;
      ForwardRow(s, s.actor, params.data(), rows.row(i).data(), z.data());
      ForwardRow(s, s.critic, params.data(), rows.row(i).data(), &v);
      for (int a = 0; a < s.num_actions; ++a) {
        EXPECT_NEAR(z[a], logits[i][a].item<float>(), 1e-5) << s.Describe();
        EXPECT_NEAR(actor.Output()(i, a), z[a], 1e-5) << s.Describe();
      }
      EXPECT_NEAR(v, value[i].item<float>(), 1e-5) << s.Describe();
      EXPECT_NEAR(critic.Output()(i, 0), v, 1e-5) << s.Describe();
    }
  }
}

TEST(RowDistributionTest, ModeIsTheFirstMostLikelyValidAction) {
  const float logits[4] = {3, 1, 3, 5};
  const uint8_t mask[4] = {1, 1, 1, 0};
  RowDistribution d(logits, mask, 4);
  EXPECT_EQ(d.Mode(), 0);
  EXPECT_EQ(d.probs[3], 0);
  EXPECT_NEAR(d.probs[0] + d.probs[1] + d.probs[2], 1, 1e-12);
  EXPECT_NEAR(d.LogProb(logits, 1), std::log(std::exp(1.0) / (2 * std::exp(3.0) + std::exp(1.0))),
              1e-12);
}

}  // namespace
}  // namespace hrc::learner
