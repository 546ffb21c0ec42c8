// The policy registry: every name a policy option, a planner's base, a training teacher or a
// regression baseline may give, resolved by one function. An explicit list (as MuJoCo MPC lists
// its tasks), no static self-registration: the baselines, the planners over them, and, for any
// other name, a trained policy from a checkpoint file or run folder.
#ifndef HRC_LEARNER_REGISTRY_H_
#define HRC_LEARNER_REGISTRY_H_

#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/env/policy.h"

namespace hrc {

// Thrown for a name that is neither registered nor a checkpoint file or run folder; the message
// names the option or key that gave it and lists the registered names.
class PolicyNameError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// What a registered name makes.
enum class PolicyKind {
  kBaseline,  // a heuristic that acts alone
  kPlanner,   // the rollout planner over planner.base, with the branches' future of `future`
};

// One entry of the registry.
struct RegisteredPolicy {
  const char* name;
  PolicyKind kind;
  PolicyFactory (*baseline)();  // baselines: their factory
  RolloutFuture future;         // planners: the future their branches see
  const char* doc;              // one line, for help texts
  bool tree = false;            // planners: search planner.tree_depth decisions, not one
};

// Returns the registry, in the order help texts list it.
const std::vector<RegisteredPolicy>& PolicyRegistry();

// Returns the registered entry called `name`, or nullptr if there is none by that name.
const RegisteredPolicy* FindRegisteredPolicy(const std::string& name);

// Returns the registered names as one comma-separated list ("random, greedy, ...").
std::string RegisteredPolicyNames();

// Returns a factory of policies for `name`: a registered baseline or planner (a planner acts
// over `config.planner.base`, itself resolved here and never a planner), else a trained policy
// from the checkpoint file or run folder `name` (acting as `config.eval.sample_actions` and
// `config.perception.mode` say). `what` names where the name came from ("--policy",
// "learner.imitation_teacher") for the error. Throws PolicyNameError for an unknown name,
// ConfigError for a planner as planner.base, CheckpointError for a bad checkpoint.
PolicyFactory ResolvePolicy(const std::string& name, const Config& config,
                            const std::string& what = "--policy");

// Returns a short display name for `name`: a registered name itself, or the run folder's name
// ("proactive" for docs/runs/proactive/ or docs/runs/proactive/checkpoint.pt).
std::string PolicyLabel(const std::string& name);

}  // namespace hrc

#endif  // HRC_LEARNER_REGISTRY_H_
