// Policies that pick the robot's next action, and the explicit registry of baselines.
#ifndef HRC_ENV_POLICY_H_
#define HRC_ENV_POLICY_H_

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hrc/env/env.h"

namespace hrc {

// What a learned policy makes of one observation.
struct PolicyOutput {
  int action = -1;                                  // the most likely valid action
  std::array<double, kMaxActions> probabilities{};  // per action of the cell; 0 if invalid
  // the critic's estimate; nothing for an actor trained with a critic that read more than the
  // observation (learner.critic_input: oracle), whose critic is not deployed
  std::optional<double> value;
};

// A scheduling policy. One instance serves one environment at a time (not thread-safe).
class Policy {
 public:
  virtual ~Policy() = default;
  // Called at the start of each episode with that episode's seed.
  virtual void Reset(uint64_t seed) { (void)seed; }
  // Returns a valid action for the current decision. Heuristics may look at the twin; learned
  // policies use only `obs` and `mask`.
  virtual int Act(const Env& env, const Observation& obs, const ActionMask& mask) = 0;
  // Returns the policy's estimate of the discounted return from `obs` (a learned critic), or
  // nothing for policies without one.
  virtual std::optional<double> Value(const Observation& obs) {
    (void)obs;
    return std::nullopt;
  }
  // Returns, for a policy that acts from the observation alone (a learned one), its most likely
  // valid action, the masked action probabilities and the value; nothing for the others (they
  // read the twin). The action equals what Act returns when the policy does not sample.
  virtual std::optional<PolicyOutput> Evaluate(const Observation& obs, const ActionMask& mask) {
    (void)obs;
    (void)mask;
    return std::nullopt;
  }
};

// Makes a fresh policy instance (one per environment or thread).
using PolicyFactory = std::function<std::unique_ptr<Policy>()>;

// Uniform over valid actions.
class RandomPolicy : public Policy {
 public:
  void Reset(uint64_t seed) override { rng_.Seed(seed ^ 0x5eed5eedULL); }
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override;

 private:
  Rng rng_;
};

// Reactive scheduler: the valid productive action that finishes soonest (relying on SSM), a
// tool change when only the other tool has work, Wait only when nothing can be done.
class GreedyPolicy : public Policy {
 public:
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override;
};

// Hand-written proactive rule: the valid productive action whose work points are farthest from
// the human's position and destination; Wait when every such action would enter the slowing
// zone (clearance below S_p + slow_margin) and the human will move on.
class ProactiveRulePolicy : public Policy {
 public:
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override;
};

// The baselines are named in the policy registry (hrc/learner/registry.h).

}  // namespace hrc

#endif  // HRC_ENV_POLICY_H_
