#include "hrc/plan/rollout.h"

#include <algorithm>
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
  // the reward keys' work left (kRewardKeys: pieces, boxes, crates)
  const int pieces = left.left[0], boxes = left.left[1], crates = left.left[2];
  const double seconds =
      pieces * planner.work_piece_s + boxes * planner.work_box_s + crates * planner.work_crate_s;
  if (seconds == 0) return 0;  // no value configured
  return w.piece * pieces + w.box * boxes + w.crate * crates + w.order + w.w_time * seconds;
}

}  // namespace

RolloutPolicy::RolloutPolicy(const PlannerConfig& config, PolicyFactory base, RolloutFuture future,
                             int depth)
    : config_(config), make_base_(std::move(base)), future_(future), depth_(depth) {
  if (depth < 1) throw std::invalid_argument("rollout: search depth below 1");
  // the tree search charges a Wait or a tool change for the motion it chooses after it
  if (depth > 1) config_.charge_next_motion = true;
  pool_ = std::make_unique<ThreadPool>(config_.threads);
  for (int w = 0; w < pool_->size(); ++w) base_.push_back(make_base_());
}

RolloutPolicy::~RolloutPolicy() = default;

void RolloutPolicy::Reset(uint64_t seed) {
  episode_seed_ = seed;
  check_config_ = true;  // the next episode may run under another config (e.g. in a sweep)
  decision_ = 0;
}

void RolloutPolicy::StartBranch(int worker, const EnvState& state, uint64_t human_seed) {
  Env& env = *scratch_[worker];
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
  if (future_ == RolloutFuture::kUntimed) {
    // the current task's work times: fresh draws from the config's ranges, the current leg's
    // given what has been worked already (the fork's own human stream)
    HumanState h = env.twin().human();
    for (int k = h.leg; k < h.num_legs; ++k) {
      const Range& r = nominal_human_->WorkRange(h.task, k);
      if (k == h.leg && !h.walking) {
        const double spent = std::max(0.0, h.legs[k].work_s - h.work_left);
        h.legs[k].work_s = h.rng.Uniform(Range{std::max(r.min, spent), std::max(r.max, spent)});
        h.work_left = h.legs[k].work_s - spent;
      } else {
        h.legs[k].work_s = h.rng.Uniform(r);
        if (k == h.leg) h.work_left = h.legs[k].work_s;
      }
    }
    env.mutable_twin().SetHuman(h);
  }
}

double RolloutPolicy::Continue(int worker, StepResult r, double score, bool moved, long* steps) {
  Env& env = *scratch_[worker];
  Policy& base = *base_[worker];
  const double end = root_time_ + config_.horizon_s;
  const double window_end = root_time_ + config_.safety_window_s;
  long n = 0;
  // a branch from a restored state to the horizon, not an episode from a reset (not RunEpisode)
  while (!r.terminated && !r.truncated && env.twin().time() < end) {
    // past the safety window the robot ignores the human: the branch's remaining length is
    // what the searched actions changed, without the noise of later halts in a sampled future
    if (moved && !env.twin().ssm_bypassed() && env.twin().time() >= window_end) {
      env.mutable_twin().BypassSsm();
    }
    const int a = base.Act(env, r.obs, r.action_mask);
    r = env.Step(a);
    moved = moved || env.cell().action(a).productive;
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
  *steps += n;
  return score;
}

void RolloutPolicy::Expand(int worker, int k, bool keep, Node* node) {
  const Node* parent = node->parent;
  Env& env = *scratch_[worker];
  Policy& base = *base_[worker];
  const uint64_t seed = BranchSeed(episode_seed_, decision_, k);
  Prefix& out = node->futures[k];
  long steps = 0;
  // the base policy's own randomness (random base) follows the branch too
  base.Reset(seed);
  if (!parent) {
    StartBranch(worker, state_, seed);
  } else {
    const Prefix& from = parent->futures[k];
    if (from.ended) {
      // the episode ended inside the parent's actions: nothing more to search
      out.reward = from.reward;
      out.moved = from.moved;
      out.ended = true;
      node->scores[k] = from.reward;
      node->steps[k] = 0;
      return;
    }
    env.Restore(from.state);
  }
  // the searched action, or where it is not valid in this future, the base's
  int a = node->action;
  if (parent) {
    const ActionMask mask = env.action_mask();
    if (!mask[a]) a = base.Act(env, env.Observe(), mask);
  }
  StepResult r = env.Step(a);
  ++steps;
  const double reward = (parent ? parent->futures[k].reward : 0) + r.reward;
  // with planner.charge_next_motion SSM stays on until the branch's first productive motion has
  // run under it: a Wait or a tool change is charged for the motion it leads to, so waiting
  // never dodges the risk
  const bool moved = (parent && parent->futures[k].moved) || env.cell().action(a).productive;
  out.reward = reward;
  out.moved = moved;
  out.ended = r.terminated || r.truncated;
  if (keep && !out.ended) {
    env.Snapshot(&out.state);
    out.mask = r.action_mask;
  }
  node->scores[k] = Continue(worker, r, reward, moved || !config_.charge_next_motion, &steps);
  node->steps[k] = steps;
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
    // the config's work-time ranges (not an episode's draws), for the untimed futures
    nominal_human_ = std::make_unique<Human>(model.human, scratch_[0]->twin().process(),
                                             env.twin().cell().layout());
  }
  if (future_ == RolloutFuture::kBelief &&
      env.twin().config().perception.mode != PerceptionMode::kTracked) {
    throw std::invalid_argument(
        "belief: plans on the goal filter, which runs only with "
        "perception.mode=tracked");
  }
  env.Snapshot(&state_);
  root_time_ = state_.twin.logic.time;
  std::vector<int> actions;
  const int num_actions = env.num_actions();
  for (int a = 0; a < num_actions; ++a) {
    if (mask[a]) actions.push_back(a);
  }
  if (actions.empty()) throw std::invalid_argument("rollout: no valid action at this decision");
  const int copies = config_.copies;

  // level by level: every valid first action, then the `width` best sequences of each level
  // extended by every action valid after them in some future
  last_ = RolloutDecision{};
  last_.score.fill(std::numeric_limits<double>::quiet_NaN());
  std::vector<std::vector<Node>> levels(depth_);
  std::vector<const Node*> parents = {nullptr};
  for (int level = 0; level < depth_; ++level) {
    std::vector<Node>& nodes = levels[level];
    for (const Node* parent : parents) {
      std::array<bool, kMaxActions> next{};
      if (!parent) {
        for (int a : actions) next[a] = true;
      } else {
        for (const Prefix& f : parent->futures) {
          if (f.ended) continue;
          for (int a = 0; a < num_actions; ++a) next[a] = next[a] || f.mask[a];
        }
      }
      for (int a = 0; a < num_actions; ++a) {
        if (!next[a]) continue;
        Node n;
        n.parent = parent;
        n.first = parent ? parent->first : a;
        n.action = a;
        n.futures.resize(copies);
        n.scores.resize(copies);
        n.steps.resize(copies);
        nodes.push_back(std::move(n));
      }
    }
    const bool keep = level + 1 < depth_;
    const int jobs = static_cast<int>(nodes.size()) * copies;
    pool_->ParallelFor(
        jobs, [&](int i, int worker) { Expand(worker, i % copies, keep, &nodes[i / copies]); });
    for (Node& n : nodes) {
      double sum = 0;
      for (int k = 0; k < copies; ++k) {
        sum += n.scores[k];
        last_.env_steps += n.steps[k];
      }
      n.mean = sum / copies;
      last_.branches += copies;
      // a first action scores the best sequence that starts with it
      double& best = last_.score[n.first];
      if (std::isnan(best) || n.mean > best) best = n.mean;
    }
    if (!keep) break;
    // the next level extends the `width` best sequences of this one (ties: the earlier) that
    // have not yet run a productive motion in some future
    std::vector<const Node*> ranked;
    for (const Node& n : nodes) {
      bool open = false;
      for (const Prefix& f : n.futures) open = open || (!f.ended && !f.moved);
      if (open || config_.tree_extend_all) ranked.push_back(&n);
    }
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const Node* x, const Node* y) { return x->mean > y->mean; });
    if (static_cast<int>(ranked.size()) > config_.tree_width) ranked.resize(config_.tree_width);
    parents = ranked;
  }
  // the best first action; ties: the lowest action index
  double best = -std::numeric_limits<double>::infinity();
  for (int a : actions) {
    if (last_.score[a] > best) {
      best = last_.score[a];
      last_.action = a;
    }
  }
  ++decision_;
  return last_.action;
}

}  // namespace hrc
