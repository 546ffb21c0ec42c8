#include "hrc/env/policy.h"

#include <functional>
#include <utility>

namespace hrc {
namespace {

// productive actions for the mounted tool, else a tool change if another tool has work
int ToolChangeOrWait(const Env& env) {
  const Cell& cell = env.cell();
  const bool other = cell.tool_change_action() >= 0 &&
                     env.twin().process().AnyProductiveWithOtherTool(env.twin().state());
  return other ? cell.tool_change_action() : cell.wait_action();
}

}  // namespace

int RandomPolicy::Act(const Env& env, const Observation& obs, const ActionMask& mask) {
  (void)obs;
  int valid[kMaxActions], n = 0;
  for (int a = 0; a < env.num_actions(); ++a) {
    if (mask[a]) valid[n++] = a;
  }
  return valid[rng_.Next() % n];
}

int GreedyPolicy::Act(const Env& env, const Observation& obs, const ActionMask& mask) {
  (void)obs;
  int best = -1;
  double best_t = 1e18;
  for (int a = 0; a < env.num_actions(); ++a) {
    if (!env.cell().action(a).productive || !mask[a]) continue;
    double t = env.Plan(a).duration;
    if (t < best_t) {
      best_t = t;
      best = a;
    }
  }
  return best >= 0 ? best : ToolChangeOrWait(env);
}

int ProactiveRulePolicy::Act(const Env& env, const Observation& obs, const ActionMask& mask) {
  (void)obs;
  const double slow = env.twin().ssm().SlowDistance();
  int best = -1;
  double best_clear = -1;
  bool any = false;
  for (int a = 0; a < env.num_actions(); ++a) {
    if (!env.cell().action(a).productive || !mask[a]) continue;
    any = true;
    double clear = env.Clearance(a);
    if (clear > best_clear) {
      best_clear = clear;
      best = a;
    }
  }
  if (!any) {
    const int fallback = ToolChangeOrWait(env);
    const int wait = env.cell().wait_action();
    if (fallback != wait && env.Clearance(fallback) < slow) return wait;
    return fallback;
  }
  return best_clear >= slow ? best : env.cell().wait_action();
}

}  // namespace hrc
