// The human's task table: what each task is, where it goes and what it does to the line
// (docs/DESIGN.md#the-human). Below both the FSM (human.h) and recorded humans (human_trace.h).
#ifndef HRC_TWIN_HUMAN_TASK_H_
#define HRC_TWIN_HUMAN_TASK_H_

#include <array>

#include "hrc/base/config.h"
#include "hrc/twin/layout.h"
#include "hrc/twin/process.h"

namespace hrc {

// The human's tasks, in the order of the task table.
enum HumanTask : int {
  kRestockA = 0,
  kRestockB,
  kCloseLidL,
  kCloseLidR,
  kBringBoxL,
  kBringBoxR,
  kDeskWork,
  kNumHumanTasks
};

// What a finished task does to the line.
enum class HumanEffect : int { kNone, kRestock, kCloseLid, kBringBox };

// The per-episode weight a task's probability scales with (human.weight_*).
enum class TaskWeight : int { kRestock, kCloseLid, kBringBox, kDesk, kNumWeights };

// One leg of a task: walk to `zone`, then work there for a duration drawn from `work`.
struct TaskLeg {
  int zone;
  Range HumanConfig::*work;
};

// One row of the human's task table.
struct HumanTaskDef {
  const char* name;
  HumanEffect effect;
  int arg;  // piece type (restock) or slot side (lid, box)
  TaskWeight weight;
  int num_legs;
  std::array<TaskLeg, 2> legs;
};

// Returns the task table, indexed by HumanTask.
const std::array<HumanTaskDef, kNumHumanTasks>& HumanTaskTable();

const char* HumanTaskName(int task);

}  // namespace hrc

#endif  // HRC_TWIN_HUMAN_TASK_H_
