// The Eigen minibatch step against torch autograd on the reference math of ppo_math.h, for every
// kind of network the spec describes (network.h).
#include "../src/learner/ppo_grad.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../src/learner/ppo_math.h"
#include "hrc/base/rng.h"

namespace hrc::learner {
namespace {

constexpr int kObs = 12, kActions = 5;

// The networks the learner.* keys and the spec can make, each checked against autograd.
struct Variant {
  const char* name;
  NetworkOptions options;
};

void PrintTo(const Variant& v, std::ostream* os) { *os << v.name; }

std::vector<Variant> Variants() {
  auto make = [](std::vector<int> actor, std::vector<int> critic, Activation a,
                 std::vector<int> actor_columns = {}, std::vector<int> critic_columns = {}) {
    NetworkOptions o;
    o.input_dim = kObs;
    o.num_actions = kActions;
    o.actor_hidden = std::move(actor);
    o.critic_hidden = std::move(critic);
    o.activation = a;
    o.actor_columns = std::move(actor_columns);
    o.critic_columns = std::move(critic_columns);
    return o;
  };
  return {
      // the default shape (2 tanh layers per head)
      {"Default", make({16, 16}, {16, 16}, Activation::kTanh)},
      // other widths, depths and activations
      {"DeepRelu", make({8, 8, 8}, {8, 8, 8}, Activation::kRelu)},
      {"OneLayer", make({16}, {16}, Activation::kTanh)},
      {"HeadsOfTheirOwn", make({16}, {8, 12}, Activation::kTanh)},
      // an asymmetric actor-critic: the actor sees 6 of the 12 columns (what a tracker gives),
      // the critic all of them (privileged fields in training only)
      {"AsymmetricCritic", make({16, 16}, {16, 16}, Activation::kTanh, {0, 1, 2, 3, 4, 5}, {})},
      // an observation history: the row is 3 frames of 4 floats, newest first; the actor reads
      // the newest frame and field 1 of the two older ones, the critic the newest frame only
      {"History", make({16, 16}, {16, 16}, Activation::kRelu, {0, 1, 2, 3, 5, 9}, {0, 1, 2, 3})},
  };
}

// the network's parameters (or, with `grad`, their gradients) flattened in parameters() order
std::vector<float> Flat(ActorCritic& net, bool grad = false) {
  std::vector<float> out;
  for (const torch::Tensor& p : net->parameters()) {
    torch::Tensor f = (grad ? p.grad() : p.detach()).flatten().contiguous();
    out.insert(out.end(), f.data_ptr<float>(), f.data_ptr<float>() + f.numel());
  }
  return out;
}

std::vector<float> FlatGrad(ActorCritic& net) { return Flat(net, true); }

// a rollout of `n` rows whose old log probabilities lie off the network's so that some ratios
// fall outside the clip range, with random masks (each row keeps its action valid)
struct Rollout {
  std::vector<float> rows;
  std::vector<uint8_t> masks;
};

Rollout MakeRollout(ActorCritic& net, int n, uint64_t seed) {
  const auto& spec = net->spec;
  EXPECT_EQ(spec.input_dim, kObs);
  Rng rng(seed);
  Rollout r;
  r.rows.resize(size_t(n) * (kObs + kRowExtra));
  r.masks.resize(size_t(n) * kActions);
  for (int i = 0; i < n; ++i) {
    float* row = r.rows.data() + size_t(i) * (kObs + kRowExtra);
    for (int k = 0; k < kObs; ++k) row[k] = static_cast<float>(2 * rng.Uniform() - 1);
    const int a = static_cast<int>(rng.Next() % kActions);
    for (int j = 0; j < kActions; ++j) r.masks[i * kActions + j] = j == a || rng.Uniform() < 0.6;
    torch::NoGradGuard no_grad;
    torch::Tensor o = torch::from_blob(row, {1, kObs}, torch::kFloat);
    torch::Tensor m = torch::from_blob(r.masks.data() + i * kActions, {1, kActions}, torch::kUInt8);
    MaskedCategorical d(net->Logits(o), m);
    row[kObs + kColAction] = static_cast<float>(a);
    row[kObs + kColLogProb] = d.LogProb(torch::tensor({int64_t(a)})).item<float>() +
                              static_cast<float>(0.6 * (2 * rng.Uniform() - 1));
    row[kObs + kColValue] = net->Value(o).item<float>() + static_cast<float>(rng.Uniform() - 0.5);
    row[kObs + kColAdvantage] = static_cast<float>(3 * (rng.Uniform() - 0.5));
    row[kObs + kColReturn] = static_cast<float>(2 * (rng.Uniform() - 0.5));
  }
  return r;
}

// the reference: the minibatch loss as PpoTrainer computed it with torch autograd
PpoLosses TorchLosses(ActorCritic& net, const Rollout& r, const std::vector<int64_t>& idx,
                      const PpoCoefficients& c) {
  const int64_t B = int64_t(r.masks.size()) / kActions, n = int64_t(idx.size());
  torch::Tensor rows =
      torch::from_blob(const_cast<float*>(r.rows.data()), {B, kObs + kRowExtra}, torch::kFloat);
  torch::Tensor masks =
      torch::from_blob(const_cast<uint8_t*>(r.masks.data()), {B, kActions}, torch::kUInt8);
  torch::Tensor ix = torch::tensor(idx);
  torch::Tensor batch = rows.index_select(0, ix);
  torch::Tensor o = batch.narrow(1, 0, kObs);
  auto col = [&](int k) { return batch.select(1, kObs + k); };
  MaskedCategorical dist(net->Logits(o), masks.index_select(0, ix));
  torch::Tensor logp = dist.LogProb(col(kColAction).to(torch::kLong));
  torch::Tensor adv = col(kColAdvantage);
  if (c.normalize_advantage && n > 1) adv = (adv - adv.mean()) / (adv.std() + 1e-8);
  return ComputePpoLosses(logp, col(kColLogProb), adv, net->Value(o), col(kColValue),
                          col(kColReturn), dist.Entropy(), c.clip_range, c.clip_range_vf,
                          c.ent_coef, c.vf_coef);
}

class PpoGradientTest : public ::testing::TestWithParam<std::tuple<Variant, double>> {};

TEST_P(PpoGradientTest, LossesAndGradientMatchTorchAutograd) {
  torch::manual_seed(3);
  const NetworkSpec spec = MakeNetworkSpec(std::get<0>(GetParam()).options);
  ActorCritic net(spec);
  // larger output weights than the init, so that the policy is far from uniform
  {
    torch::NoGradGuard no_grad;
    net->actor.back()->weight.mul_(100);
  }
  const Rollout r = MakeRollout(net, 40, 11);
  const std::vector<int64_t> idx = {3, 17, 0, 25, 39, 8, 8, 12, 30, 21, 5, 14};
  PpoCoefficients c{0.2, std::get<1>(GetParam()), 0.01, 0.5, true};

  PpoLosses ref = TorchLosses(net, r, idx, c);
  ref.total.backward();
  const std::vector<float> want = FlatGrad(net);

  ASSERT_EQ(spec.size(), int64_t(want.size()));
  const std::vector<float> params = Flat(net);
  std::vector<float> grad(spec.size(), 7.f);  // overwritten, not accumulated
  PpoGradient step(spec);
  for (int pass = 0; pass < 2; ++pass) {  // the second pass reuses the work matrices
    MinibatchStats s = step.Compute(params.data(), r.rows.data(), r.masks.data(), idx.data(),
                                    int(idx.size()), c, grad.data());
    EXPECT_NEAR(s.policy, ref.policy.item<double>(), 1e-5);
    EXPECT_NEAR(s.value, ref.value.item<double>(), 1e-5);
    EXPECT_NEAR(s.entropy, ref.entropy.item<double>(), 1e-5);
    EXPECT_NEAR(s.clip_fraction, ref.clip_fraction, 1e-7);  // torch's mean is in float
    EXPECT_NEAR(s.approx_kl, ref.approx_kl, 1e-5);
  }
  EXPECT_GT(ref.clip_fraction, 0.1);  // the clipped branch is exercised
  double scale = 0;
  for (float g : want) scale = std::max(scale, double(std::abs(g)));
  ASSERT_GT(scale, 1e-3);
  for (size_t i = 0; i < want.size(); ++i) {
    ASSERT_NEAR(grad[i], want[i], 1e-4 * scale) << "parameter " << i;
  }
}

// every network, without and with value clipping
INSTANTIATE_TEST_SUITE_P(Networks, PpoGradientTest,
                         ::testing::Combine(::testing::ValuesIn(Variants()),
                                            ::testing::Values(0.0, 0.2)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param).name) +
                                  (std::get<1>(info.param) > 0 ? "ValueClip" : "");
                         });

class PpoGradientImitationTest : public ::testing::TestWithParam<Variant> {};

TEST_P(PpoGradientImitationTest, CrossEntropyGradientMatchesTorchAutograd) {
  torch::manual_seed(4);
  const NetworkSpec spec = MakeNetworkSpec(GetParam().options);
  ActorCritic net(spec);
  const Rollout r = MakeRollout(net, 30, 12);
  const std::vector<int64_t> idx = {1, 4, 9, 16, 25, 29, 0, 7};
  PpoCoefficients c;
  c.imitation = true;
  c.vf_coef = 0.5;
  // the reference: -mean log pi(label) + vf_coef * mse(return, value)
  const int64_t B = 30;
  torch::Tensor rows =
      torch::from_blob(const_cast<float*>(r.rows.data()), {B, kObs + kRowExtra}, torch::kFloat);
  torch::Tensor masks =
      torch::from_blob(const_cast<uint8_t*>(r.masks.data()), {B, kActions}, torch::kUInt8);
  torch::Tensor ix = torch::tensor(idx);
  torch::Tensor batch = rows.index_select(0, ix);
  torch::Tensor o = batch.narrow(1, 0, kObs);
  MaskedCategorical dist(net->Logits(o), masks.index_select(0, ix));
  torch::Tensor ce = -dist.LogProb(batch.select(1, kObs + kColAction).to(torch::kLong)).mean();
  torch::Tensor vf = torch::mse_loss(batch.select(1, kObs + kColReturn), net->Value(o));
  (ce + 0.5 * vf).backward();
  const std::vector<float> want = FlatGrad(net);
  // agreement by hand: the most likely valid action against the label
  torch::Tensor mode = dist.Mode();
  double agree = 0;
  for (size_t k = 0; k < idx.size(); ++k) {
    agree += mode[k].item<int64_t>() == int64_t(batch[k][kObs + kColAction].item<float>());
  }

  std::vector<float> grad(spec.size());
  PpoGradient step(spec);
  MinibatchStats s = step.Compute(Flat(net).data(), r.rows.data(), r.masks.data(), idx.data(),
                                  int(idx.size()), c, grad.data());
  EXPECT_NEAR(s.policy, ce.item<double>(), 1e-5);
  EXPECT_NEAR(s.value, vf.item<double>(), 1e-5);
  EXPECT_NEAR(s.agreement, agree / idx.size(), 1e-12);
  double scale = 0;
  for (float g : want) scale = std::max(scale, double(std::abs(g)));
  for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(grad[i], want[i], 1e-4 * scale) << i;
}

INSTANTIATE_TEST_SUITE_P(Networks, PpoGradientImitationTest, ::testing::ValuesIn(Variants()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ClipGradNormTest, ScalesOnlyAboveTheLimit) {
  std::vector<float> g = {3, 4};
  EXPECT_NEAR(ClipGradNorm(g.data(), 2, 1.0), 5.0, 1e-12);
  EXPECT_NEAR(g[0], 3 / (5 + 1e-6), 1e-6);
  EXPECT_NEAR(g[1], 4 / (5 + 1e-6), 1e-6);
  std::vector<float> small = {0.3f, 0.4f};
  ClipGradNorm(small.data(), 2, 1.0);
  EXPECT_EQ(small[0], 0.3f);
  EXPECT_EQ(small[1], 0.4f);
}

TEST(AdamStepTest, MatchesTorchAdamOverSeveralSteps) {
  torch::Tensor p = torch::tensor({0.5f, -1.0f, 2.0f}, torch::requires_grad());
  torch::optim::Adam adam({p}, torch::optim::AdamOptions(0.01).eps(1e-5));
  std::vector<float> ours = {0.5f, -1.0f, 2.0f}, m(3, 0.f), v(3, 0.f);
  const float grads[3][3] = {{0.1f, -0.2f, 0.3f}, {1.0f, 0.0f, -0.5f}, {-0.3f, 0.7f, 0.01f}};
  for (int step = 0; step < 3; ++step) {
    p.mutable_grad() = torch::from_blob(const_cast<float*>(grads[step]), {3}).clone();
    adam.step();
    AdamStep(ours.data(), grads[step], m.data(), v.data(), 3, step + 1, 0.01, 1e-5);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(ours[i], p[i].item<float>(), 1e-6) << step;
  }
}

}  // namespace
}  // namespace hrc::learner
