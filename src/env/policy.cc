#include "hrc/env/policy.h"

#include <functional>
#include <utility>

namespace hrc {
namespace {

// productive actions for the mounted tool, else a tool change if the other tool has work
int ToolChangeOrWait(const Env& env) {
  const ProcessState& s = env.twin().state();
  return env.twin().process().AnyProductive(s, OtherTool(s.tool)) ? kToolChange : kWait;
}

}  // namespace

int RandomPolicy::Act(const Env& env, const Observation& obs, const ActionMask& mask) {
  (void)env;
  (void)obs;
  int valid[kNumActions], n = 0;
  for (int a = 0; a < kNumActions; ++a) {
    if (mask[a]) valid[n++] = a;
  }
  return valid[rng_.Next() % n];
}

int GreedyPolicy::Act(const Env& env, const Observation& obs, const ActionMask& mask) {
  (void)obs;
  int best = -1;
  double best_t = 1e18;
  for (int a = 0; a < kNumActions; ++a) {
    if (!IsProductive(a) || !mask[a]) continue;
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
  for (int a = 0; a < kNumActions; ++a) {
    if (!IsProductive(a) || !mask[a]) continue;
    any = true;
    double clear = env.Clearance(a);
    if (clear > best_clear) {
      best_clear = clear;
      best = a;
    }
  }
  if (!any) {
    int fallback = ToolChangeOrWait(env);
    if (fallback == kToolChange && env.Clearance(kToolChange) < slow) return kWait;
    return fallback;
  }
  return best_clear >= slow ? best : kWait;
}

}  // namespace hrc
