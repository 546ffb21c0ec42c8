// The digital twin of the cell: process, human, robot motion and SSM advanced tick by tick.
// Knows nothing of learning or rendering.
#ifndef HRC_TWIN_H_
#define HRC_TWIN_H_

#include <mujoco/mujoco.h>

#include <memory>

#include "hrc/cell_model.h"
#include "hrc/config.h"
#include "hrc/human.h"
#include "hrc/motion.h"
#include "hrc/process.h"
#include "hrc/rng.h"
#include "hrc/ssm.h"

namespace hrc {

// What the robot carries.
enum class Payload : int { kNone = 0, kPiece, kBox, kCrate };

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

// One cell: an mjModel copy and mjData of its own, the process state, the human and the robot.
// Not thread-safe: one thread drives one Twin; different Twins may run in parallel.
class Twin {
 public:
  Twin(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
       const Config& config);
  ~Twin();
  Twin(const Twin&) = delete;
  Twin& operator=(const Twin&) = delete;

  // Starts a new episode: initial process state, robot at home (rail at 0), human at the desk,
  // random stream seeded with `seed`.
  void Reset(uint64_t seed);

  // Starts the motion plan of robot `action` (not Wait; must be valid).
  void StartAction(int action);

  // Advances one control tick (config env.control_dt): human, SSM, speed override, robot.
  void Tick();

  // Returns whether an action's trajectory is in progress.
  bool busy() const { return busy_; }

  // Returns the planned duration of `action` from the current state at override 1.
  double PlannedDuration(int action) const;

  // Returns the motion plan `action` would follow from the current state.
  MotionPlan PlanFor(int action) const;

  // Writes the logical state into the scene: mocap poses of human, boxes, crates and tools,
  // and colours of pieces, lids and payloads. Called at every process event and on demand
  // (the renderer calls it before each frame).
  void SyncScene();

  // Returns the separation between the human volume and the robot (links, tool, payload), m.
  double ComputeSeparation() const;

  // Returns the human volume as a box.
  Aabb HumanBox() const;

  double time() const { return time_; }
  double speed_override() const { return override_; }
  double separation() const { return separation_; }
  bool physics_fault() const { return fault_; }
  int current_action() const { return busy_ ? plan_.action : kWait; }
  const Segment* current_segment() const { return busy_ ? &plan_.segments[seg_] : nullptr; }
  double rail_x() const { return q_ref_[0]; }
  const JointVector& q_ref() const { return q_ref_; }
  void TcpPosition(double tcp[3]) const;
  Payload payload() const { return payload_; }
  int mounted_tool() const { return mounted_tool_; }

  const ProcessState& state() const { return state_; }
  const Human& human() const { return human_; }
  // For tests and what-if scenarios (e.g. Human::Hold).
  Human& mutable_human() { return human_; }
  const Process& process() const { return process_; }
  const Ssm& ssm() const { return ssm_; }
  const Planner& planner() const { return *planner_; }
  const Config& config() const { return config_; }
  const TwinCounters& counters() const { return counters_; }
  const mjModel* model() const { return model_; }
  const mjData* data() const { return data_; }
  mjData* mutable_data() { return data_; }

 private:
  void Advance(double dtau);
  void ApplyEvent(const Segment& seg);
  void SetPose();
  void StepPhysics(double dt);

  std::shared_ptr<const CellModel> cell_;
  std::shared_ptr<const Planner> planner_;
  Config config_;
  Process process_;
  Ssm ssm_;
  Human human_;
  Rng rng_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  int substeps_ = 1;
  double servo_lead_[kRobotDof] = {};

  ProcessState state_;
  double time_ = 0;
  double override_ = 1;
  double separation_ = 1e9;
  bool busy_ = false;
  bool fault_ = false;
  MotionPlan plan_;
  int seg_ = 0;
  double seg_t_ = 0;
  JointVector q_ref_{}, qd_ref_{};
  Payload payload_ = Payload::kNone;
  int payload_type_ = 0;
  int mounted_tool_ = kComponentGripper;
  bool crate_away_[2] = {false, false};
  TwinCounters counters_;
};

}  // namespace hrc

#endif  // HRC_TWIN_H_
