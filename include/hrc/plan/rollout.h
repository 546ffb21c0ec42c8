// Model-predictive scheduling on the twin: the `rollout` policy simulates every valid action
// forward on forks of the twin and picks the best; `clairvoyant` does the same on exact copies
// (the true human future) and bounds what any scheduler of this action set could reach;
// `belief` plans on forks whose human intent is drawn from the goal filter (tracked perception);
// `tree` and `tree-clairvoyant` search several decisions deep.
#ifndef HRC_PLAN_ROLLOUT_H_
#define HRC_PLAN_ROLLOUT_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/thread_pool.h"
#include "hrc/env/env.h"
#include "hrc/env/policy.h"

namespace hrc {

// What the planner found at one decision.
struct RolloutDecision {
  int action = -1;
  std::array<double, kMaxActions> score;  // mean branch score per action; NaN if invalid
  int branches = 0;                       // branches simulated
  long env_steps = 0;                     // environment steps simulated in them
};

// At each decision, for every valid action and each of `planner.copies` futures: restore the
// decision's state into a scratch environment on the kinematic twin (Env::Fork with a seed from
// the planner's RNG, or Env::Restore for kExact; for kBelief a fork whose human's hidden intent
// is then drawn by IntentFilter::SampleHuman from the decision's filter state), take the action,
// continue with the base policy until `planner.horizon_s` simulated seconds have passed (or the
// episode ends) and score the branch with the environment's own reward. Past
// `planner.safety_window_s` (and, with `planner.charge_next_motion`, once the branch's first
// productive motion has run under SSM, so that a Wait or a tool change is charged for the motion it
// leads to) the scratch twin bypasses SSM (Twin::BypassSsm): the human's future is chaotic in the
// robot's actions, so later halts are noise, and the time the branch needs is what the action
// changed. At the horizon the branch adds the base policy's value estimate where it has one (a
// trained checkpoint) or else the work value (the reward of the work left minus its nominal robot
// time, planner.work_*_s). The action with the best mean score wins; ties go to the lowest action
// index. Every action sees the same futures (common random numbers; forks key the human's streams
// per task, Human::KeyTaskStreams). Branch seeds depend only on the episode seed, the decision
// index and the copy, so results do not depend on `planner.threads`. The evaluated environment is
// only read (Env::Snapshot).
//
// With a search depth above 1 (the `tree` planners), each further level extends the
// `planner.tree_width` best sequences of the level before that have not yet run a productive
// motion in some future (all of them with `planner.tree_extend_all`) by every action valid after
// them (open loop: the same action in every future; where it is not valid, the base's action),
// and a first action scores its best sequence. SSM then stays on until a branch's first
// productive motion has run (planner.charge_next_motion is implied), so a Wait is charged for
// the motion the search chooses after it.
//
// Not thread-safe: one instance serves one environment; it runs its branches on its own pool of
// `planner.threads` threads.
class RolloutPolicy : public Policy {
 public:
  // `depth` decisions are searched per branch: 1 is the rollout planner, more the tree search
  // (planner.tree_depth, planner.tree_width).
  RolloutPolicy(const PlannerConfig& config, PolicyFactory base, RolloutFuture future,
                int depth = 1);
  ~RolloutPolicy() override;

  void Reset(uint64_t seed) override;
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override;

  // Returns what the last call of Act found.
  const RolloutDecision& last_decision() const { return last_; }

 private:
  // a searched sequence of actions in one future: the state after it
  struct Prefix {
    EnvState state;      // kept only where a deeper level extends it
    ActionMask mask{};   // the valid actions after it
    double reward = 0;   // the sequence's reward
    bool ended = false;  // the episode ended within it
    bool moved = false;  // a productive motion ran in it
  };
  // a sequence of actions: its parent's, then `action`; per future its prefix and its score
  // (the sequence, then the base policy to the horizon and the leaf value)
  struct Node {
    const Node* parent = nullptr;
    int first = -1, action = -1;  // the sequence's first and last action
    std::vector<Prefix> futures;
    std::vector<double> scores;
    std::vector<long> steps;
    double mean = 0;
  };
  // puts worker's scratch environment into the decision's state `state` for the future of
  // `human_seed` (a fork, an exact copy, or a fork with the human's intent drawn from the belief)
  void StartBranch(int worker, const EnvState& state, uint64_t human_seed);
  // future k of `node`: its parent's prefix (or the decision's state) then its action under SSM
  // (where that action is not valid in this future, the base's), kept in node->futures[k] if
  // `keep`; then the base policy to the horizon: node->scores[k], node->steps[k]
  void Expand(int worker, int k, bool keep, Node* node);
  // continues worker's scratch environment from `r` with the base policy to the horizon; adds
  // the rewards and the leaf value to `score` and the steps to `steps`. SSM is bypassed past the
  // safety window once `moved`, or else once the base's first productive motion has run
  double Continue(int worker, StepResult r, double score, bool moved, long* steps);

  PlannerConfig config_;
  PolicyFactory make_base_;
  RolloutFuture future_;
  int depth_ = 1;         // searched decisions per branch (1: the rollout planner)
  double root_time_ = 0;  // the decision's simulated time
  uint64_t episode_seed_ = 0;
  long decision_ = 0;
  std::unique_ptr<ThreadPool> pool_;
  // per worker of the pool: a scratch environment of the evaluated env's cell and its base policy
  std::vector<std::unique_ptr<Env>> scratch_;
  std::vector<std::unique_ptr<Policy>> base_;
  const CellModel* scratch_cell_ = nullptr;  // the cell the scratch environments were made for
  std::unique_ptr<Human> nominal_human_;     // the config's human (untimed futures)
  std::string scratch_config_;               // and their config (YAML), checked once per episode
  bool check_config_ = true;                 // set by Reset
  EnvState state_;
  RolloutDecision last_;
};

}  // namespace hrc

#endif  // HRC_PLAN_ROLLOUT_H_
