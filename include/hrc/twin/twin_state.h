// The twin's state as a value (docs/DESIGN.md#state-as-a-value): the logic besides MuJoCo's
// (process, human, robot motion, SSM, counters), MuJoCo's mjData, and their byte format for
// checkpoints.
#ifndef HRC_TWIN_TWIN_STATE_H_
#define HRC_TWIN_TWIN_STATE_H_

#include <mujoco/mujoco.h>

#include <array>
#include <string>

#include "hrc/base/config.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/human.h"
#include "hrc/twin/motion.h"
#include "hrc/twin/process.h"
#include "hrc/twin/ssm.h"
#include "hrc/twin/stopping.h"

namespace hrc {

// Safety and motion counters accumulated tick by tick.
struct TwinCounters {
  int halts = 0;           // override drops to zero while an action is in progress
  double halted_s = 0;     // override zero while an action is in progress
  double slowed_s = 0;     // override in (0, 1) while an action is in progress
  double proximity_s = 0;  // integral of SSM proximity depth while an action is in progress
  double min_separation = 1e9;
  long physics_steps = 0;
  long ticks = 0;
};

template <typename V>
void Fields(V& v, TwinCounters& s) {
  v(s.halts, s.halted_s, s.slowed_s, s.proximity_s, s.min_separation, s.physics_steps, s.ticks);
}

// The conditions an episode runs under: the human's and the SSM's parameters (the config's, or
// drawn per episode where the config randomizes them). Part of the state, so a restored or
// forked twin runs under the conditions of the state it came from.
struct TwinConditions {
  HumanConfig human;
  SsmConfig ssm;
  bool operator==(const TwinConditions&) const = default;
};

template <typename V>
void Fields(V& v, TwinConditions& s) {
  v(s.human, s.ssm);
}

// The twin's state besides MuJoCo's: process, human, robot motion, SSM and counters.
struct TwinLogic {
  TwinConditions conditions;
  ProcessState process;
  HumanState human;
  double time = 0;
  double override = 1;  // SSM speed override (ramped)
  double separation = 1e9;
  bool busy = false;  // an action's trajectory is in progress
  bool fault = false;
  MotionPlan plan;  // the running action
  int seg = 0;
  double seg_t = 0;
  JointVector q_ref{}, qd_ref{};
  Payload payload = Payload::kNone;
  int mounted_tool = 0;  // the tool on the flange (-1 between detach and attach)
  TwinCounters counters;
  // field format 2 on: a stop requested from outside the SSM (RequestStop), and the last SSM
  // tick's robot speed towards the human and S_p at that speed (iso15066_speed; else 0 and the
  // constant S_p)
  bool stop_requested = false;
  double approach_speed = 0;
  double protective_distance = 0;
};

template <typename V>
void Fields(V& v, TwinLogic& s) {
  v(s.conditions, s.process, s.human, s.time, s.override, s.separation, s.busy, s.fault, s.plan,
    s.seg, s.seg_t, s.q_ref, s.qd_ref, s.payload, s.mounted_tool, s.counters);
  v(s.stop_requested, s.approach_speed, s.protective_distance);
}

// MuJoCo's part of the state: a full copy of the twin's mjData made with mj_copyData (a value:
// copying a PhysicsState copies the data).
class PhysicsState {
 public:
  PhysicsState() = default;
  PhysicsState(const PhysicsState& other);
  PhysicsState& operator=(const PhysicsState& other);
  PhysicsState(PhysicsState&& other) noexcept;
  PhysicsState& operator=(PhysicsState&& other) noexcept;
  ~PhysicsState();

  // Copies `d` (a data of model `m`) into this state, reusing its memory.
  void Save(const mjModel* m, const mjData* d);
  // Copies this state into `d` (a data of model `m`). Throws std::invalid_argument if the
  // state is empty or was saved from a model of other sizes.
  void Restore(const mjModel* m, mjData* d) const;

  // Returns the state as bytes (mjData's info header and main buffer) and back.
  std::string ToBytes() const;
  void FromBytes(const mjModel* m, const std::string& bytes);

  bool empty() const { return data_ == nullptr; }
  const mjData* data() const { return data_; }

 private:
  const mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
};

// A twin's complete state. Restoring it into any twin of the same cell and config (on any
// thread) gives the same future, bit for bit.
struct TwinState {
  TwinLogic logic;
  PhysicsState physics;
};

class ByteWriter;
class ByteReader;

// Writes `state` as bytes (for checkpoints) and reads it back. GetTwinState throws
// std::invalid_argument for bytes of another format or build.
void PutTwinState(const TwinState& state, ByteWriter* w);
TwinState GetTwinState(const mjModel* m, ByteReader* r);

// The legacy reader of twin state tag v1 (b05eb74; hrc/base/formats.h): reads, after the tag,
// the size of TwinLogic of the writing build and its members as that build's memory, and returns
// the logic. Throws std::invalid_argument unless the size is this build's (TwinLogicV1Size).
TwinLogic ReadTwinLogicV1(ByteReader* r);
// Returns the size a v1 writer of this build's memory layout recorded, for tests that build v1
// bytes.
size_t TwinLogicV1Size();

}  // namespace hrc

#endif  // HRC_TWIN_TWIN_STATE_H_
