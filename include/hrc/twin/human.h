// The human operator: a probabilistic finite state machine moving a kinematic volume
// (docs/DESIGN.md#the-human). Its state is a value (HumanState); the FSM (Human) is immutable.
#ifndef HRC_TWIN_HUMAN_H_
#define HRC_TWIN_HUMAN_H_

#include <array>
#include <memory>

#include "hrc/base/config.h"
#include "hrc/base/rng.h"
#include "hrc/twin/human_trace.h"
#include "hrc/twin/layout.h"
#include "hrc/twin/process.h"

namespace hrc {

// One leg of the current task with its drawn work time.
struct HumanLeg {
  int zone = 0;
  double work_s = 0;
};

template <typename V>
void Fields(V& v, HumanLeg& s) {
  v(s.zone, s.work_s);
}

// Everything that determines the human's future: position, the current task and its drawn
// durations, the per-episode weights and the human's own random stream.
// One assignment of a task whose effects run during its last leg's work
// (EffectTiming::kDuring): variable `fluent` moves by `sign` per step, `total` steps evenly over
// the work, `done` of them taken.
struct DuringStep {
  int fluent = 0, sign = 0, total = 0, done = 0;
};

template <typename V>
void Fields(V& v, DuringStep& s) {
  v(s.fluent, s.sign, s.total, s.done);
}

struct HumanState {
  std::array<double, kMaxTasks> weight{};  // per-episode task weights (the cell's tasks)
  Point2 position{}, velocity{};
  int task = 0;  // a row of the cell's task table
  std::array<HumanLeg, kMaxLegs> legs{};
  int num_legs = 1, leg = 0;
  bool walking = false;
  double speed = 1, work_left = 0;
  Rng rng;  // the human's random stream (tasks, durations, speeds)
  // nonzero (forks): each task reseeds `rng` from this key and its index (Human::KeyTaskStreams)
  uint64_t task_key = 0;
  long tasks_started = 0;
  // trace replay (human.source: trace): seconds since the reset and the trace's point cursor
  double trace_t = 0;
  long trace_point = 0;
  // the current task's effects that run during its last leg's work (twin state field format 4 on)
  std::array<DuringStep, kMaxDuring> during{};
  int num_during = 0;

  // Returns the zone of the current leg's destination.
  int target_zone() const { return legs[leg].zone; }
  // Returns the zone the human stands in (kZoneNone while walking between zones).
  int current_zone() const { return walking ? kZoneNone : legs[leg].zone; }
  // Writes the zones the human will still go to in this task (current leg first) into `zones`
  // (room for kMaxLegs); returns how many.
  int RemainingRoute(int zones[kMaxLegs]) const;
};

template <typename V>
void Fields(V& v, HumanState& s) {
  v(s.weight, s.position, s.velocity, s.task, s.legs, s.num_legs, s.leg, s.walking, s.speed,
    s.work_left, s.rng, s.task_key, s.tasks_started, s.trace_t, s.trace_point);
  if (v.version() >= 4) v(s.during, s.num_during);  // the twin state's field format 4 on
}

// The human FSM. Each task is a list of legs: walk to a zone, then work there for a while; the
// task's effect on the process state is applied when its last leg's work ends, starts, or
// during it, as the task's `effects_at` says (EffectTiming). The human is the leader:
// nothing the robot does changes what the human does. Immutable; safe to share between threads.
class Human {
 public:
  // With `trace`, the human replays it instead of choosing tasks: its position, walking and
  // task follow the trace, and a labelled task's effect applies when its label ends with the
  // human at the task's last zone (and the line allows it), whatever its effects_at.
  Human(const HumanConfig& config, const Process& process, const CellLayout& layout,
        std::shared_ptr<const HumanTrace> trace = nullptr);

  // Seeds the human's stream with `seed`, draws the per-episode weights, puts the human at the
  // desk and picks a first task.
  void Reset(const ProcessState& state, uint64_t seed, HumanState* h) const;

  // Re-draws the per-episode weights from their configured ranges with the human's own stream
  // (forks use this after reseeding, so they cannot know the episode's true weights).
  void DrawWeights(HumanState* h) const;

  // From the next task on, task k draws from a stream of its own, seeded from `key` and k,
  // instead of continuing one sequential stream. Two forks with the same key whose line states
  // differ (so whose humans may choose different tasks) still share every task's random numbers:
  // the planner's branches compare actions on common futures.
  void KeyTaskStreams(uint64_t key, HumanState* h) const;

  // Advances the human by `dt` seconds. Applies task effects to `state`; returns true if the
  // process state changed.
  bool Step(double dt, ProcessState* state, HumanState* h) const;

  // Puts the human in `zone`, working there (no effect on the line) for `seconds`; then the FSM
  // goes on. For tests and what-if scenarios.
  void Hold(int zone, double seconds, HumanState* h) const;

  // Writes into `w` the weight of each task starting now in line state `s` for per-episode task
  // weights `weight` (0 for a task the line does not call for: a full feeder, no full open box,
  // no empty slot); a task is drawn with probability proportional to it.
  void TaskWeights(const ProcessState& s, const std::array<double, kMaxTasks>& weight,
                   double w[kMaxTasks]) const;

  // Returns the number of tasks of the cell's task table.
  int num_tasks() const { return static_cast<int>(tasks_.size()); }
  // Returns the zone of task `task`'s last leg (where its effect happens).
  int LastZone(int task) const;
  // Returns the work-time range of leg `leg` of task `task` under this human's configuration.
  const Range& WorkRange(int task, int leg) const { return tasks_[task].work[leg]; }
  // Returns the range task `task`'s per-episode weight is drawn from under this configuration.
  const Range& WeightRange(int task) const { return weight_ranges_[weight_group_[task]]; }

  // Returns the seconds left in the current task if walking went at the current speed.
  double TaskTimeLeft(const HumanState& h) const;

  // Returns where the human stands to work in `zone` (x, y).
  const Point2& ZonePoint(int zone) const { return layout_.zone[zone]; }

 private:
  void StartTask(const ProcessState& state, HumanState* h) const;
  // trace replay: moves the human to the trace's sample at h->trace_t
  bool FollowTrace(ProcessState* state, HumanState* h) const;
  // applies task `task`'s effects now; returns whether the line changed
  bool ApplyEffects(ProcessState* state, int task) const;
  // the task's last leg's work ended: its effects (effects_at end) or its last steps (during)
  bool Finish(ProcessState* state, HumanState* h) const;
  // the human arrived at its task's last zone: effects_at start applies the effects, during
  // fixes the steps it will take
  bool BeginLastWork(ProcessState* state, HumanState* h) const;
  // effects_at during: takes the steps due now (all that are left once the work is done)
  bool TakeDuringSteps(ProcessState* state, HumanState* h) const;

  // a task row with the configuration's numbers bound into it
  struct BoundTask {
    std::vector<Expr> when;
    bool deficit = false;
    Expr level, capacity, boost, below;
    std::vector<int> zones;
    std::vector<Range> work;
    std::vector<EffectGroup> effects;
    EffectTiming effects_at = EffectTiming::kEnd;
  };

  HumanConfig config_;
  const Process* process_;
  CellLayout layout_;
  std::shared_ptr<const HumanTrace> trace_;
  std::vector<BoundTask> tasks_;
  std::vector<Range> weight_ranges_;  // per weight group
  std::vector<int> weight_group_;     // per task
  int start_zone_ = 0, idle_task_ = 0;
};

}  // namespace hrc

#endif  // HRC_TWIN_HUMAN_H_
