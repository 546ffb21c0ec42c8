#include "hrc/learner/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "hrc/base/rng.h"
#include "hrc/env/vec_env.h"
#include "hrc/eval/eval.h"
#include "test_util.h"

namespace hrc {
namespace {

const int kOracleDim = ObsDim(PerceptionMode::kOracle);

// "(N floats)": the width of `mode`'s layout as the checkpoint refusals name it
std::string Floats(PerceptionMode mode) {
  std::string out = "(";  // (appended: GCC 12 warns falsely on "(" + std::string&&)
  out += std::to_string(ObsDim(mode));
  out += " floats)";
  return out;
}
constexpr PerceptionMode kOracle = PerceptionMode::kOracle, kTracked = PerceptionMode::kTracked,
                         kSeed = PerceptionMode::kSeed;

// A toy masked task: the observation shows a target among 4 actions; a random half of the other
// actions is masked out; reward 1 for the target. Episodes last 4 steps; every 3rd episode is
// truncated instead of terminated.
class ToyEnv : public BatchEnv {
 public:
  explicit ToyEnv(int n)
      : n_(n),
        rng_(n),
        obs_(n * 4),
        mask_(n * 4),
        reward_(n),
        term_(n),
        trunc_(n),
        final_(n * 4),
        t_(n),
        episodes_(n) {}
  int num_envs() const override { return n_; }
  int obs_dim() const override { return 4; }
  int num_actions() const override { return 4; }
  void Reset() override {
    for (int i = 0; i < n_; ++i) Draw(i);
  }
  void Step(const int* actions) override {
    for (int i = 0; i < n_; ++i) {
      EXPECT_TRUE(mask_[i * 4 + actions[i]]) << "the learner chose a masked action";
      reward_[i] = actions[i] == target_[i] ? 1.f : 0.f;
      hits_ += actions[i] == target_[i];
      ++steps_;
      term_[i] = trunc_[i] = 0;
      if (++t_[i] == 4) {
        t_[i] = 0;
        (++episodes_[i] % 3 == 0 ? trunc_ : term_)[i] = 1;
        std::copy(obs_.begin() + i * 4, obs_.begin() + i * 4 + 4, final_.begin() + i * 4);
      }
      Draw(i);
    }
  }
  const float* obs() const override { return obs_.data(); }
  const uint8_t* action_mask() const override { return mask_.data(); }
  const float* reward() const override { return reward_.data(); }
  const uint8_t* terminated() const override { return term_.data(); }
  const uint8_t* truncated() const override { return trunc_.data(); }
  const float* final_obs() const override { return final_.data(); }
  // with a teacher, it knows the target
  const int* teacher_action() const override { return teacher_ ? target_.data() : nullptr; }
  void set_teacher(bool on) { teacher_ = on; }
  std::vector<std::string> SaveState() const override { return {}; }
  void LoadState(const std::vector<std::string>&) override {}

  double TakeHitRate() {
    double r = steps_ ? double(hits_) / steps_ : 0;
    hits_ = steps_ = 0;
    return r;
  }

 private:
  void Draw(int i) {
    target_.resize(n_);
    target_[i] = static_cast<int>(rng_.Next() % 4);
    for (int a = 0; a < 4; ++a) {
      obs_[i * 4 + a] = a == target_[i] ? 1.f : 0.f;
      mask_[i * 4 + a] = a == target_[i] || rng_.Uniform() < 0.5;
    }
  }
  int n_;
  bool teacher_ = false;
  Rng rng_;
  std::vector<float> obs_;
  std::vector<uint8_t> mask_;
  std::vector<float> reward_;
  std::vector<uint8_t> term_, trunc_;
  std::vector<float> final_;
  std::vector<int> t_, episodes_, target_;
  long hits_ = 0, steps_ = 0;
};

LearnerConfig SmallConfig() {
  LearnerConfig c;
  c.n_steps = 64;
  c.batch_size = 64;
  c.n_epochs = 4;
  c.learning_rate = 1e-3;
  c.hidden = 32;
  return c;
}

// the deterministic policy picks the toy task's target for each of the 4 targets
void ExpectPicksTheTarget(const PpoTrainer& trainer) {
  float obs[16] = {};
  uint8_t mask[16];
  for (int k = 0; k < 4; ++k) obs[k * 4 + k] = 1;
  std::fill(mask, mask + 16, 1);
  int actions[4];
  trainer.Predict(obs, mask, 4, actions);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(actions[k], k);
}

TEST(PpoTest, SolvesToyMaskedTaskWithinSmallBudget) {
  ToyEnv env(8);
  PpoTrainer trainer(SmallConfig(), 4, 4, 3);
  env.Reset();
  double first = 0, last = 0;
  for (int u = 0; u < 30; ++u) {  // 15,360 steps
    trainer.Iterate(&env);
    (u == 0 ? first : last) = env.TakeHitRate();
  }
  EXPECT_LT(first, 0.7);  // about 0.4 at random over the valid actions
  EXPECT_GT(last, 0.9);
  ExpectPicksTheTarget(trainer);
  // and never a masked action, even against its preference
  float obs[16] = {};
  uint8_t mask[16];
  for (int k = 0; k < 4; ++k) obs[k * 4 + k] = 1;
  std::fill(mask, mask + 16, 1);
  for (int k = 0; k < 4; ++k) mask[k * 4 + k] = 0;
  int actions[4];
  trainer.Predict(obs, mask, 4, actions);
  for (int k = 0; k < 4; ++k) EXPECT_NE(actions[k], k);
}

TEST(PpoTest, ImitationLearnsTheTeachersActionsWithoutReward) {
  ToyEnv env(8);
  LearnerConfig c = SmallConfig();
  c.imitation_steps = 64;
  c.imitation_epochs = 4;
  c.imitation_lr = 3e-3;
  PpoTrainer trainer(c, 4, 4, 5);
  env.Reset();
  EXPECT_THROW(trainer.Imitate(&env), std::invalid_argument);  // no teacher
  env.set_teacher(true);
  ImitationMetrics first = trainer.Imitate(&env);
  EXPECT_EQ(first.round, 0);
  EXPECT_EQ(first.samples, 8 * 64);
  EXPECT_EQ(env.TakeHitRate(), 1.0);  // round 0: the teacher acts
  EXPECT_LT(first.agreement, 0.7);    // the untrained student does not know the target
  ImitationMetrics m;
  for (int round = 1; round < 6; ++round) m = trainer.Imitate(&env);
  EXPECT_EQ(m.round, 5);
  EXPECT_EQ(m.samples, 6 * 8 * 64);   // every round's labels are kept
  EXPECT_GT(m.agreement, 0.95);       // the student, acting, picks the teacher's action
  EXPECT_GT(env.TakeHitRate(), 0.9);  // and later rounds are acted by the student
  trainer.EndImitation();
  ExpectPicksTheTarget(trainer);
}

Config ShortTraining() {
  Config c =
      hrc_test::MakeConfig({"env.time_limit_min=4", "learner.n_steps=16", "learner.batch_size=32",
                            "learner.n_epochs=2", "learner.hidden=16"});
  return c;
}

TEST(PpoTest, ShortTrainingIsIdenticalAcrossThreadCounts) {
  Config c = ShortTraining();
  std::vector<float> params[2];
  double value_loss[2];
  for (int run = 0; run < 2; ++run) {
    VecEnv env(c, 4, run == 0 ? 1 : 3, 21);
    PpoTrainer trainer(c.learner, kOracleDim, kNumActions, 21);
    env.Reset();
    UpdateMetrics m;
    for (int u = 0; u < 3; ++u) m = trainer.Iterate(&env);
    params[run] = trainer.Parameters();
    value_loss[run] = m.value_loss;
  }
  EXPECT_EQ(params[0], params[1]);
  EXPECT_EQ(value_loss[0], value_loss[1]);
}

TEST(PpoTest, ResumeFromCheckpointContinuesExactly) {
  Config c = ShortTraining();
  std::string path = testing::TempDir() + "/resume_test.pt";
  // uninterrupted: 4 updates
  VecEnv a(c, 3, 2, 8);
  PpoTrainer ta(c.learner, kOracleDim, kNumActions, 8);
  a.Reset();
  for (int u = 0; u < 4; ++u) ta.Iterate(&a);
  // interrupted after 2, resumed in fresh objects
  {
    VecEnv b(c, 3, 2, 8);
    PpoTrainer tb(c.learner, kOracleDim, kNumActions, 8);
    b.Reset();
    for (int u = 0; u < 2; ++u) tb.Iterate(&b);
    tb.Save(path, &b);
  }
  VecEnv r(c, 3, 1, 8);
  PpoTrainer tr(c.learner, kOracleDim, kNumActions, 8);
  tr.Load(path, &r);
  EXPECT_EQ(tr.timesteps(), 2 * 16 * 3);
  for (int u = 0; u < 2; ++u) tr.Iterate(&r);
  EXPECT_EQ(tr.Parameters(), ta.Parameters());
  EXPECT_EQ(std::vector<float>(r.obs(), r.obs() + 3 * kOracleDim),
            std::vector<float>(a.obs(), a.obs() + 3 * kOracleDim));
}

std::string CheckpointError(const std::function<void()>& f) {
  try {
    f();
  } catch (const hrc::CheckpointError& e) {
    return e.what();
  }
  return "";
}

TEST(PpoTest, BadCheckpointsGiveClearErrors) {
  std::string dir = testing::TempDir();
  std::string corrupt = dir + "/corrupt.pt";
  std::ofstream(corrupt) << "this is not a checkpoint";
  ToyEnv toy(2);
  PpoTrainer trainer(SmallConfig(), 4, 4, 0);
  std::string m = CheckpointError([&] { trainer.Load(corrupt, &toy); });
  EXPECT_NE(m.find(corrupt + ": not a HRC Twin checkpoint"), std::string::npos) << m;
  m = CheckpointError([&] { trainer.Load(dir + "/missing.pt", &toy); });
  EXPECT_NE(m.find("missing.pt: cannot read checkpoint"), std::string::npos) << m;
  // wrong shape: a toy checkpoint (obs 4, actions 4) for the cell's policy (kOracleDim,
  // kNumActions)
  std::string toy_ckpt = dir + "/toy.pt";
  toy.Reset();
  trainer.Save(toy_ckpt, &toy);
  m = CheckpointError([&] { TrainedPolicyFactory(toy_ckpt); });
  EXPECT_NE(m.find("checkpoint has obs_dim 4, n_actions 4"), std::string::npos) << m;
  LearnerConfig wide = SmallConfig();
  wide.hidden = 48;
  PpoTrainer other(wide, 4, 4, 0);
  m = CheckpointError([&] { other.Load(toy_ckpt, &toy); });
  EXPECT_NE(m.find("hidden 32; expected"), std::string::npos) << m;
}

TEST(PpoTest, CheckpointCarriesRunStateAndChecksum) {
  std::string path = testing::TempDir() + "/run_state.pt";
  ToyEnv toy(2);
  toy.Reset();
  PpoTrainer trainer(SmallConfig(), 4, 4, 0);
  const std::string run_state("bytes\0of the run", 17);
  trainer.Save(path, &toy, run_state);
  EXPECT_EQ(ReadCheckpointRunState(path), run_state);
  PpoTrainer back(SmallConfig(), 4, 4, 5);
  EXPECT_EQ(back.Load(path, nullptr), run_state);
  EXPECT_EQ(back.Parameters(), trainer.Parameters());
  // any flipped byte of the payload is caught by the checksum (or breaks the archive)
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (size_t at : {bytes.size() / 3, bytes.size() / 2}) {
    std::string damaged = bytes;
    damaged[at] ^= 1;
    std::string bad = testing::TempDir() + "/flipped.pt";
    std::ofstream(bad, std::ios::binary) << damaged;
    std::string m = CheckpointError([&] { back.Load(bad, nullptr); });
    EXPECT_TRUE(m.find(bad + ": checksum mismatch") == 0 || m.find(bad + ": not a HRC") == 0) << m;
  }
}

TEST(PpoTest, NonFiniteParametersAreRefused) {
  std::string path = testing::TempDir() + "/nan_toy.pt";
  PpoTrainer trainer(SmallConfig(), 4, 4, 0);
  std::vector<float> p = trainer.Parameters();
  p.back() = std::nanf("");
  trainer.SetParameters(p);
  trainer.Save(path, nullptr);
  PpoTrainer back(SmallConfig(), 4, 4, 0);
  std::string m = CheckpointError([&] { back.Load(path, nullptr); });
  EXPECT_NE(m.find(path + ": parameter '"), std::string::npos) << m;
  EXPECT_NE(m.find("holds NaN or Inf values; the checkpoint is refused"), std::string::npos) << m;
  EXPECT_THROW(trainer.SetParameters({1.0f}), std::invalid_argument);
}

TEST(PpoTest, CheckpointWithoutEnvironmentsIsNotResumable) {
  std::string path = testing::TempDir() + "/no_envs.pt";
  PpoTrainer trainer(SmallConfig(), 4, 4, 0);
  trainer.Save(path, nullptr);
  ToyEnv toy(2);
  std::string m = CheckpointError([&] { PpoTrainer(SmallConfig(), 4, 4, 0).Load(path, &toy); });
  EXPECT_NE(m.find("holds no environment state; it can be evaluated but not resumed"),
            std::string::npos)
      << m;
}

TEST(PpoTest, FailedSaveKeepsThePreviousCheckpoint) {
  std::string path = testing::TempDir() + "/kept.pt";
  PpoTrainer trainer(SmallConfig(), 4, 4, 0);
  trainer.Save(path, nullptr, "first");
  // a folder where the temporary file would go makes the write fail
  std::filesystem::remove_all(path + ".tmp");
  std::filesystem::create_directories(path + ".tmp");
  EXPECT_THROW(trainer.Save(path, nullptr, "second"), IoError);
  std::filesystem::remove_all(path + ".tmp");
  EXPECT_EQ(ReadCheckpointRunState(path), "first");
}

TEST(PpoTest, CheckpointRefusesAnotherObservationLayout) {
  const std::string dir = testing::TempDir();
  // a cell-shaped checkpoint trained on the tracked layout
  const int tracked_dim = ObsDim(PerceptionMode::kTracked);
  PpoTrainer tracked(SmallConfig(), tracked_dim, kNumActions, 0, "tracked");
  const std::string file = dir + "/tracked.pt";
  tracked.Save(file, nullptr);
  EXPECT_NO_THROW(TrainedPolicyFactory(file, false, PerceptionMode::kTracked));
  std::string m = CheckpointError([&] { TrainedPolicyFactory(file); });
  EXPECT_NE(m.find(file + ": trained on observation layout 'tracked' " + Floats(kTracked) +
                   ", this run uses 'oracle' " + Floats(kOracle) + "; set perception.mode=tracked"),
            std::string::npos)
      << m;
  // the goal filter's leave model changes what the leave_s input means: it is part of the layout
  const std::string conditional =
      ObservationLayoutName(PerceptionMode::kTracked, LeaveModel::kConditional);
  EXPECT_EQ(conditional, "tracked+conditional-leave");
  PpoTrainer tracked_conditional(SmallConfig(), tracked_dim, kNumActions, 0, conditional);
  const std::string conditional_file = dir + "/tracked_conditional.pt";
  tracked_conditional.Save(conditional_file, nullptr);
  EXPECT_NO_THROW(TrainedPolicyFactory(conditional_file, false, PerceptionMode::kTracked,
                                       LeaveModel::kConditional));
  m = CheckpointError(
      [&] { TrainedPolicyFactory(conditional_file, false, PerceptionMode::kTracked); });
  EXPECT_NE(m.find("trained on observation layout 'tracked+conditional-leave' " + Floats(kTracked) +
                   ", this run uses 'tracked' " + Floats(kTracked) +
                   "; set perception.mode=tracked "
                   "perception.intent_leave_model=conditional to run it"),
            std::string::npos)
      << m;
  m = CheckpointError([&] {
    TrainedPolicyFactory(file, false, PerceptionMode::kTracked, LeaveModel::kConditional);
  });
  EXPECT_NE(m.find("set perception.mode=tracked to run it"), std::string::npos) << m;
  // so is the adaptive one, which learns the operator's stays
  const std::string adaptive =
      ObservationLayoutName(PerceptionMode::kTracked, LeaveModel::kAdaptive);
  EXPECT_EQ(adaptive, "tracked+adaptive-leave");
  EXPECT_EQ(ObservationLayoutSettings(adaptive),
            "perception.mode=tracked perception.intent_leave_model=adaptive");
  m = CheckpointError([&] {
    TrainedPolicyFactory(conditional_file, false, PerceptionMode::kTracked, LeaveModel::kAdaptive);
  });
  EXPECT_NE(m.find("this run uses 'tracked+adaptive-leave' " + Floats(kTracked) +
                   "; set perception.mode=tracked "
                   "perception.intent_leave_model=conditional to run it"),
            std::string::npos)
      << m;
  // the leave model is a tracked-mode setting: the other layouts ignore it
  EXPECT_EQ(ObservationLayoutName(PerceptionMode::kSeed, LeaveModel::kConditional), "seed");
  PpoTrainer oracle(SmallConfig(), tracked_dim, kNumActions, 0, "oracle");
  m = CheckpointError([&] { oracle.Load(file, nullptr); });
  EXPECT_NE(m.find("trained on observation layout 'tracked'"), std::string::npos) << m;
  // checkpoints from before perception modes hold no layout: they are oracle checkpoints
  const std::string v1 = HRC_SOURCE_DIR "/tests/data/checkpoint_v1.pt";
  m = CheckpointError([&] { TrainedPolicyFactory(v1, false, PerceptionMode::kTracked); });
  EXPECT_NE(m.find("trained on observation layout 'oracle' " + Floats(kOracle)), std::string::npos)
      << m;
  m = CheckpointError([&] { TrainedPolicyFactory(v1, false, PerceptionMode::kSeed); });
  EXPECT_NE(m.find("trained on observation layout 'oracle' " + Floats(kOracle) +
                   ", this run uses 'seed' " + Floats(kSeed) + "; set perception.mode=oracle"),
            std::string::npos)
      << m;
  // a seed checkpoint runs in seed mode only
  PpoTrainer seed(SmallConfig(), ObsDim(PerceptionMode::kSeed), kNumActions, 0, "seed");
  const std::string seed_file = dir + "/seed.pt";
  seed.Save(seed_file, nullptr);
  EXPECT_NO_THROW(TrainedPolicyFactory(seed_file, false, PerceptionMode::kSeed));
  m = CheckpointError([&] { TrainedPolicyFactory(seed_file); });
  EXPECT_NE(m.find(seed_file + ": trained on observation layout 'seed' " + Floats(kSeed) +
                   ", this run uses 'oracle' " + Floats(kOracle) + "; set perception.mode=seed"),
            std::string::npos)
      << m;
  m = CheckpointError([&] { TrainedPolicyFactory(seed_file, false, PerceptionMode::kTracked); });
  EXPECT_NE(
      m.find("trained on observation layout 'seed' " + Floats(kSeed) + ", this run uses 'tracked'"),
      std::string::npos)
      << m;
}

TEST(PpoTest, CommittedVersionOneCheckpointStillEvaluates) {
  // the proactive run committed before checksums: checkpoint version 1 (no envelope)
  const std::string file = HRC_SOURCE_DIR "/tests/data/checkpoint_v1.pt";
  EXPECT_NO_THROW(TrainedPolicyFactory(file));
  std::string m = CheckpointError([&] { ReadCheckpointRunState(file); });
  EXPECT_NE(m.find("written by an older version"), std::string::npos) << m;
}

// saves a policy for the cell after `updates` PPO iterations on two environments
std::string SaveCellPolicy(const Config& c, const std::string& name, int updates) {
  std::string path = testing::TempDir() + "/" + name;
  VecEnv env(c, 2, 1, 1);
  PpoTrainer trainer(c.learner, kOracleDim, kNumActions, 1);
  env.Reset();
  for (int u = 0; u < updates; ++u) trainer.Iterate(&env);
  trainer.Save(path, &env);
  return path;
}

TEST(PpoTest, TrainedPolicyActsValidlyInTheCell) {
  Config c = ShortTraining();
  std::string path = SaveCellPolicy(c, "cell_policy.pt", 1);
  EvalResult r = Evaluate(c, "trained", TrainedPolicyFactory(path), 2, 50, 2);
  EXPECT_EQ(r.episodes.size(), 2u);
  EXPECT_GT(r.episodes[0].decisions, 0);

  // sampling: only valid actions (Env::Step throws otherwise), reproducible per seed and
  // thread count, and not the argmax policy
  auto sampled = TrainedPolicyFactory(path, true);
  EvalResult s1 = Evaluate(c, "sampled", sampled, 2, 50, 1);
  EvalResult s2 = Evaluate(c, "sampled", sampled, 2, 50, 2);
  for (int e = 0; e < 2; ++e) {
    EXPECT_EQ(s1.episodes[e].sim_s, s2.episodes[e].sim_s);
    EXPECT_EQ(s1.episodes[e].decisions, s2.episodes[e].decisions);
  }
  EXPECT_TRUE(s1.episodes[0].decisions != r.episodes[0].decisions ||
              s1.episodes[0].sim_s != r.episodes[0].sim_s ||
              s1.episodes[1].sim_s != r.episodes[1].sim_s);
}

// collection, evaluation and serving act through one row forward pass: the trainer's (its flat
// parameters, as collection reads them) and the trained policy's of the saved checkpoint (as
// hrc_eval and hrc_serve load it) give the same action and value, for a network of another depth
// and activation, which the checkpoint records
TEST(PpoTest, EveryForwardPathGivesTheSameActionAndValue) {
  Config c = ShortTraining();
  c.learner.depth = 3;
  c.learner.activation = Activation::kRelu;
  const std::string path = testing::TempDir() + "/deep_relu.pt";
  VecEnv env(c, 2, 1, 1);
  PpoTrainer trainer(c.learner, kOracleDim, kNumActions, 1);
  env.Reset();
  trainer.Iterate(&env);
  trainer.Save(path, &env);
  auto policy = TrainedPolicyFactory(path)();  // the default config says 2 tanh layers
  const Env cell(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  Rng rng(9);
  for (int k = 0; k < 40; ++k) {
    Observation obs(kOracleDim);
    for (float& x : obs) x = static_cast<float>(2 * rng.Uniform() - 1);
    ActionMask mask{};
    uint8_t bytes[kMaxActions] = {};
    for (int a = 0; a < kNumActions; ++a)
      bytes[a] = mask[a] = a == k % kNumActions || rng.Uniform() < 0.5;
    int predicted = -1;
    trainer.Predict(obs.data(), bytes, 1, &predicted);
    std::optional<PolicyOutput> out = policy->Evaluate(obs, mask);
    ASSERT_TRUE(out);
    EXPECT_EQ(out->action, predicted);
    EXPECT_TRUE(mask[out->action]);
    EXPECT_EQ(policy->Act(cell, obs, mask), predicted);
  }
  // a trainer of another shape refuses it, naming both
  PpoTrainer shallow(ShortTraining().learner, kOracleDim, kNumActions, 1);
  std::string m = CheckpointError([&] { shallow.Load(path, &env); });
  EXPECT_NE(m.find("checkpoint has 3 relu layers per head; expected 2 tanh"), std::string::npos)
      << m;
}

// trains an asymmetric actor-critic on `mode`'s observation (a layout without some oracle field)
// and checks the rows, the deployed actor and the refusal of a symmetric trainer
void CheckAsymmetricCritic(PerceptionMode mode) {
  Config c = ShortTraining();
  c.perception.mode = mode;
  c.learner.critic_input = CriticInput::kOracle;
  const int obs_dim = ObsDim(mode);
  const std::string layout = ObservationLayoutName(mode);
  // the rows: the mode's observation, then the oracle layout's fields of the same state
  VecEnv env(c, 2, 1, 5);
  env.SetOracleFields(true);
  ASSERT_EQ(env.obs_dim(), obs_dim + kOracleDim);
  env.Reset();
  Env same(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  const Observation first = same.Reset(5).obs;  // environment 0's first seed
  std::vector<float> oracle(kOracleDim);
  same.ObserveOracle(oracle.data());
  const float* row = env.obs();
  EXPECT_EQ(std::vector<float>(row, row + obs_dim), std::vector<float>(first.begin(), first.end()));
  EXPECT_EQ(std::vector<float>(row + obs_dim, row + obs_dim + kOracleDim), oracle);

  const std::string path = testing::TempDir() + "/asymmetric_" + layout + ".pt";
  PpoTrainer trainer(c.learner, obs_dim, kNumActions, 5, layout);
  const UpdateMetrics m = trainer.Iterate(&env);
  EXPECT_TRUE(std::isfinite(m.value_loss));
  trainer.Save(path, &env);
  // the deployed actor reads the mode's observation alone and has no value
  auto policy = TrainedPolicyFactory(path, false, mode)();
  const ActionMask mask = same.action_mask();
  uint8_t bytes[kMaxActions] = {};
  for (int a = 0; a < kNumActions; ++a) bytes[a] = mask[a];
  int predicted = -1;
  trainer.Predict(first.data(), bytes, 1, &predicted);
  std::optional<PolicyOutput> out = policy->Evaluate(first, mask);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->action, predicted);
  EXPECT_FALSE(out->value.has_value());
  EXPECT_FALSE(policy->Value(first).has_value());
  // a trainer whose critic reads the observation refuses it, naming the key
  LearnerConfig symmetric = c.learner;
  symmetric.critic_input = CriticInput::kObservation;
  PpoTrainer other(symmetric, obs_dim, kNumActions, 5, layout);
  VecEnv plain(c, 2, 1, 5);
  const std::string msg = CheckpointError([&] { other.Load(path, &plain); });
  EXPECT_NE(msg.find("critic reads 'oracle'; expected 'observation' (learner.critic_input)"),
            std::string::npos)
      << msg;
}

TEST(PpoTest, AsymmetricCriticTrainsOnOracleFieldsAndDeploysTheActorAlone) {
  CheckAsymmetricCritic(PerceptionMode::kTracked);
}

TEST(PpoTest, AsymmetricCriticWorksOnTheSeedLayout) {
  // seed lacks the oracle's task and time left: its critic may read them as tracked's does
  CheckAsymmetricCritic(PerceptionMode::kSeed);
}

TEST(PpoTest, SampledPolicyFollowsTheMaskedDistribution) {
  // an untrained actor is near-uniform over the valid actions: a sampled policy visits several
  // of them from one state, never an invalid one, and the argmax policy always the same one
  Config c = ShortTraining();
  std::string path = SaveCellPolicy(c, "untrained.pt", 0);
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), c);
  ResetResult rr = env.Reset(3);
  std::set<int> sampled_actions, argmax_actions;
  auto argmax = TrainedPolicyFactory(path)();
  auto p = TrainedPolicyFactory(path, true)();
  for (uint64_t seed = 0; seed < 200; ++seed) {
    p->Reset(seed);
    int a = p->Act(env, rr.obs, rr.action_mask);
    ASSERT_TRUE(rr.action_mask[a]) << a;
    sampled_actions.insert(a);
    argmax_actions.insert(argmax->Act(env, rr.obs, rr.action_mask));
  }
  int valid = 0;
  for (bool v : rr.action_mask) valid += v;
  EXPECT_EQ(static_cast<int>(sampled_actions.size()), valid);
  EXPECT_EQ(argmax_actions.size(), 1u);
}

}  // namespace
}  // namespace hrc
