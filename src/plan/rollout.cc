#include "hrc/plan/rollout.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "hrc/base/rng.h"

namespace hrc {
namespace {

// the human seed of copy `k` at decision `decision` of the episode seeded `seed`: a function of
// these three only (not of the thread that runs the branch)
uint64_t BranchSeed(uint64_t seed, long decision, int k) {
  Rng rng(seed ^ 0x9e3779b97f4a7c15ULL);
  uint64_t h = rng.Next();
  rng.Seed(h ^ (static_cast<uint64_t>(decision) * 0xbf58476d1ce4e5b9ULL));
  h = rng.Next();
  rng.Seed(h ^ (static_cast<uint64_t>(k) * 0x94d049bb133111ebULL));
  return rng.Next();
}

// the value of `env`'s state for a base without one: what the remaining work earns (progress
// rewards and the order bonus) minus its nominal robot time at the living penalty, so that a
// branch that did more work by its horizon is credited with the time it saved
double WorkValue(const Env& env, const PlannerConfig& planner) {
  const RewardConfig& w = env.twin().config().reward;
  const WorkLeft left = env.twin().process().Remaining(env.twin().state());
  const double seconds = left.pieces * planner.work_piece_s + left.boxes * planner.work_box_s +
                         left.crates * planner.work_crate_s;
  if (seconds == 0) return 0;  // no value configured
  return w.piece * left.pieces + w.box * left.boxes + w.crate * left.crates + w.order +
         w.w_time * seconds;
}

}  // namespace

RolloutPolicy::RolloutPolicy(const PlannerConfig& config, PolicyFactory base, RolloutFuture future)
    : config_(config), make_base_(std::move(base)), future_(future) {
  pool_ = std::make_unique<ThreadPool>(config_.threads);
  for (int w = 0; w < pool_->size(); ++w) base_.push_back(make_base_());
}

RolloutPolicy::~RolloutPolicy() = default;

void RolloutPolicy::Reset(uint64_t seed) {
  episode_seed_ = seed;
  check_config_ = true;  // the next episode may run under another config (e.g. in a sweep)
  decision_ = 0;
}

double RolloutPolicy::Branch(int worker, const EnvState& state, int action, uint64_t human_seed,
                             long* steps) {
  Env& env = *scratch_[worker];
  Policy& base = *base_[worker];
  if (future_ == RolloutFuture::kExact) {
    env.Restore(state);
  } else {
    env.Fork(state, human_seed);
  }
  if (future_ == RolloutFuture::kBelief) {
    // the human's hidden intent: a draw from what the decision's filter state knows
    HumanState h = env.twin().human();
    env.intent_filter().SampleHuman(state.logic.perception.intent, env.twin().state(), &h);
    env.mutable_twin().SetHuman(h);
  }
  // the base policy's own randomness (random base) follows the branch too
  base.Reset(human_seed);
  const double t0 = state.twin.logic.time;
  const double end = t0 + config_.horizon_s;
  const double window_end = t0 + config_.safety_window_s;
  StepResult r = env.Step(action);
  // with planner.charge_next_motion SSM stays on until the branch's first productive motion has
  // run under it: a Wait or a tool change is charged for the motion it leads to, so waiting
  // never dodges the risk
  bool moved = IsProductive(action) || !config_.charge_next_motion;
  double score = r.reward;
  long n = 1;
  while (!r.terminated && !r.truncated && env.twin().time() < end) {
    // past the safety window the robot ignores the human: the branch's remaining length is
    // what the action changed, without the noise of later halts in a sampled future
    if (moved && !env.twin().ssm_bypassed() && env.twin().time() >= window_end) {
      env.mutable_twin().BypassSsm();
    }
    const int a = base.Act(env, r.obs, r.action_mask);
    r = env.Step(a);
    moved = moved || IsProductive(a);
    score += r.reward;
    ++n;
  }
  if (!r.terminated && !r.truncated) {
    if (std::optional<double> v = base.Value(r.obs)) {
      score += *v;
    } else {
      score += WorkValue(env, config_);
    }
  }
  *steps = n;
  return score;
}

int RolloutPolicy::Act(const Env& env, const Observation& obs, const ActionMask& mask) {
  (void)obs;
  // scratch environments of the evaluated env's cell and config, made again when they change
  bool remake = scratch_cell_ != &env.twin().cell();
  if (check_config_) {
    std::string yaml = ToYaml(env.twin().config());
    remake = remake || yaml != scratch_config_;
    scratch_config_ = std::move(yaml);
    check_config_ = false;
  }
  if (remake) {
    scratch_.clear();
    // branches run on the kinematic twin (the planner's model), whatever the episode's physics
    Config model = env.twin().config();
    model.env.physics = Physics::kKinematic;
    for (int w = 0; w < pool_->size(); ++w) {
      scratch_.push_back(
          std::make_unique<Env>(env.twin().shared_cell(), env.twin().shared_planner(), model));
    }
    scratch_cell_ = &env.twin().cell();
  }
  if (future_ == RolloutFuture::kBelief &&
      env.twin().config().perception.mode != PerceptionMode::kTracked) {
    throw std::invalid_argument(
        "belief: plans on the goal filter, which runs only with "
        "perception.mode=tracked");
  }
  env.Snapshot(&state_);
  std::vector<int> actions;
  for (int a = 0; a < kNumActions; ++a) {
    if (mask[a]) actions.push_back(a);
  }
  if (actions.empty()) throw std::invalid_argument("rollout: no valid action at this decision");
  const int copies = config_.copies;
  const int n = static_cast<int>(actions.size()) * copies;
  std::vector<double> scores(n);
  std::vector<long> steps(n);
  pool_->ParallelFor(n, [&](int i, int worker) {
    const int a = actions[i / copies], k = i % copies;
    scores[i] = Branch(worker, state_, a, BranchSeed(episode_seed_, decision_, k), &steps[i]);
  });
  // the best mean score; ties: the lowest action index
  last_ = RolloutDecision{};
  last_.score.fill(std::numeric_limits<double>::quiet_NaN());
  double best = -std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < actions.size(); ++j) {
    double sum = 0;
    for (int k = 0; k < copies; ++k) sum += scores[j * copies + k];
    const double mean = sum / copies;
    last_.score[actions[j]] = mean;
    if (mean > best) {
      best = mean;
      last_.action = actions[j];
    }
  }
  last_.branches = n;
  for (long s : steps) last_.env_steps += s;
  ++decision_;
  return last_.action;
}

}  // namespace hrc
