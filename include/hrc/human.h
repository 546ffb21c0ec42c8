// The human operator: a probabilistic finite state machine moving a kinematic volume (SPEC §5).
#ifndef HRC_HUMAN_H_
#define HRC_HUMAN_H_

#include <array>

#include "hrc/config.h"
#include "hrc/process.h"
#include "hrc/rng.h"

namespace hrc {

// Places the human works at.
enum HumanZone : int {
  kZoneFeederA = 0,
  kZoneSlotL,
  kZoneSlotR,
  kZoneFeederB,
  kZoneShelf,
  kZoneBoxStack,
  kZoneDesk,
  kNumHumanZones,
  kZoneNone = -1
};

// The human's tasks.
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

const char* HumanTaskName(int task);

// Returns where the human stands to work in `zone` (x, y).
std::array<double, 2> HumanZonePoint(int zone);

// The human FSM. Each task is a list of legs: walk to a zone, then work there for a while; the
// task's effect on the process state is applied when its last leg ends. The human is the leader:
// nothing the robot does changes what the human does.
class Human {
 public:
  Human(const HumanConfig& config, const Process& process);

  // Draws the per-episode weights from `rng`, puts the human at the desk and picks a first task.
  void Reset(const ProcessState& state, Rng* rng);

  // Advances the human by `dt` seconds. Applies task effects to `state`; returns true if the
  // process state changed.
  bool Step(double dt, ProcessState* state, Rng* rng);

  // Puts the human in `zone`, working there (no effect on the line) for `seconds`; then the FSM
  // goes on. For tests and what-if scenarios.
  void Hold(int zone, double seconds);

  const std::array<double, 2>& position() const { return pos_; }
  const std::array<double, 2>& velocity() const { return vel_; }
  int task() const { return task_; }
  bool walking() const { return walking_; }
  // Returns the zone of the current leg's destination.
  int target_zone() const { return legs_[leg_].zone; }
  // Returns the zone the human stands in (kZoneNone while walking between zones).
  int current_zone() const { return walking_ ? kZoneNone : legs_[leg_].zone; }
  // Writes the zones the human will still go to in this task (current leg first) into `zones`;
  // returns how many (1 or 2).
  int RemainingRoute(int zones[2]) const;
  // Returns the seconds left in the current task if walking went at the current speed.
  double TaskTimeLeft() const;
  // Returns the human volume's half-extents (x, y, z); the volume stands on the floor.
  static constexpr double kHalf[3] = {0.25, 0.2, 0.9};

 private:
  struct Leg {
    int zone;
    double work_s;
  };
  void StartTask(const ProcessState& state, Rng* rng);
  bool Finish(ProcessState* state);

  HumanConfig config_;
  const Process* process_;
  double weight_[kNumHumanTasks];
  std::array<double, 2> pos_{}, vel_{};
  int task_ = kDeskWork;
  std::array<Leg, 2> legs_{};
  int n_legs_ = 1, leg_ = 0;
  bool walking_ = false;
  double speed_ = 1, work_left_ = 0;
};

}  // namespace hrc

#endif  // HRC_HUMAN_H_
