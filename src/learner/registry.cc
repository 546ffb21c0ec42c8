#include "hrc/learner/registry.h"

#include <filesystem>
#include <memory>

#include "hrc/base/file_io.h"
#include "hrc/learner/ppo.h"
#include "hrc/plan/rollout.h"

namespace hrc {
namespace {

// a factory of a baseline of type P
template <typename P>
PolicyFactory Baseline() {
  return [] { return std::make_unique<P>(); };
}

}  // namespace

const std::vector<RegisteredPolicy>& PolicyRegistry() {
  static const std::vector<RegisteredPolicy> registry = {
      {"random", PolicyKind::kBaseline, Baseline<RandomPolicy>, RolloutFuture::kSampled,
       "uniform over the valid actions"},
      {"greedy", PolicyKind::kBaseline, Baseline<GreedyPolicy>, RolloutFuture::kSampled,
       "the valid productive action that finishes soonest, relying on SSM"},
      {"proactive-rule", PolicyKind::kBaseline, Baseline<ProactiveRulePolicy>,
       RolloutFuture::kSampled,
       "the productive action farthest from the human; waits when every one would slow"},
      {"rollout", PolicyKind::kPlanner, nullptr, RolloutFuture::kSampled,
       "the rollout planner on forks whose human draws its own future (deployable)"},
      {"clairvoyant", PolicyKind::kPlanner, nullptr, RolloutFuture::kExact,
       "the rollout planner on exact copies of the episode (an upper bound, not deployable)"},
      {"belief", PolicyKind::kPlanner, nullptr, RolloutFuture::kBelief,
       "the rollout planner on forks drawn from the goal filter's belief (tracked mode)"},
      {"tree", PolicyKind::kPlanner, nullptr, RolloutFuture::kSampled,
       "the tree search: planner.tree_depth decisions deep on sampled forks (deployable)", true},
      {"tree-belief", PolicyKind::kPlanner, nullptr, RolloutFuture::kBelief,
       "the tree search on forks drawn from the goal filter's belief (tracked mode)", true},
      {"tree-untimed", PolicyKind::kPlanner, nullptr, RolloutFuture::kUntimed,
       "the tree search on sampled forks that also redraw the current task's work times (the "
       "present state without the remaining work: what a perfect tracker could know)",
       true},
      {"tree-clairvoyant", PolicyKind::kPlanner, nullptr, RolloutFuture::kExact,
       "the tree search on exact copies of the episode (the frontier bound, not deployable)", true},
  };
  return registry;
}

const RegisteredPolicy* FindRegisteredPolicy(const std::string& name) {
  for (const RegisteredPolicy& p : PolicyRegistry()) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

std::string RegisteredPolicyNames() {
  std::string names;
  for (const RegisteredPolicy& p : PolicyRegistry()) {
    names += (names.empty() ? "" : ", ") + std::string(p.name);
  }
  return names;
}

PolicyFactory ResolvePolicy(const std::string& name, const Config& config,
                            const std::string& what) {
  if (const RegisteredPolicy* p = FindRegisteredPolicy(name)) {
    if (p->kind == PolicyKind::kBaseline) return p->baseline();
    // the planner over its base policy, which acts alone
    const RegisteredPolicy* base = FindRegisteredPolicy(config.planner.base);
    if (base && base->kind == PolicyKind::kPlanner) {
      throw ConfigError("config: key 'planner.base' is the planner '" + config.planner.base +
                        "'; a planner's base must act alone: a baseline (random, greedy, "
                        "proactive-rule) or a checkpoint file or run folder");
    }
    const RolloutFuture future = p->future;
    if (future == RolloutFuture::kBelief && config.perception.mode != PerceptionMode::kTracked) {
      throw ConfigError(what + " '" + name +
                        "': plans on the goal filter's belief, which runs only with "
                        "perception.mode=tracked (this config: " +
                        PerceptionModeName(config.perception.mode) +
                        "); set perception.mode=tracked or choose another planner");
    }
    PolicyFactory base_factory = ResolvePolicy(config.planner.base, config, "planner.base");
    PlannerConfig planner = config.planner;
    if (future == RolloutFuture::kExact) planner.copies = 1;  // exact copies are all alike
    const int depth = p->tree ? planner.tree_depth : 1;
    return [planner, base_factory, future, depth] {
      return std::make_unique<RolloutPolicy>(planner, base_factory, future, depth);
    };
  }
  if (KindOfPath(name) != PathKind::kMissing) {
    return TrainedPolicyFactory(name, config.eval.sample_actions, config.perception.mode,
                                config.perception.intent_leave_model, Cell::Load(config.env.cell));
  }
  throw PolicyNameError(what + " '" + name + "': unknown policy (known: " +
                        RegisteredPolicyNames() + ") and no such checkpoint or run folder");
}

std::string PolicyLabel(const std::string& name) {
  if (FindRegisteredPolicy(name)) return name;
  std::filesystem::path path = std::filesystem::path(name).lexically_normal();
  if (path.filename().empty()) path = path.parent_path();  // a trailing slash
  if (KindOfPath(path.string()) == PathKind::kFile) path = path.parent_path();
  std::string label = path.filename().string();
  return label.empty() || label == ".." || label == "." ? name : label;
}

}  // namespace hrc
