// The digital twin of the cell: process, human, robot motion and SSM advanced tick by tick.
// Knows nothing of learning or rendering. Its whole state is a value (TwinState) that can be
// copied, saved and restored (docs/DESIGN.md#state-as-a-value).
#ifndef HRC_TWIN_TWIN_H_
#define HRC_TWIN_TWIN_H_

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/rng.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/human.h"
#include "hrc/twin/motion.h"
#include "hrc/twin/process.h"
#include "hrc/twin/ssm.h"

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
  int mounted_tool = kComponentGripper;  // kNoTool between detach and attach
  std::array<bool, 2> crate_away{};      // the crate of station A / B is on the robot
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
    s.seg, s.seg_t, s.q_ref, s.qd_ref, s.payload, s.mounted_tool, s.crate_away, s.counters);
  if (v.version() >= 2) v(s.stop_requested, s.approach_speed, s.protective_distance);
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

// Returns the bounding capsule of geom `g` of model `m` at its pose in `d` (a box: along its
// longest axis, with the radius covering its cross-section).
Capsule GeomCapsule(const mjModel* m, const mjData* d, int g);

// Writes `state` as bytes (for checkpoints) and reads it back. GetTwinState throws
// std::invalid_argument for bytes of another format or build.
void PutTwinState(const TwinState& state, ByteWriter* w);
TwinState GetTwinState(const mjModel* m, ByteReader* r);

// One cell: mjData of its own on the shared immutable mjModel, the process state, the human and
// the robot. Not thread-safe: one thread drives one Twin; different Twins may run in parallel.
class Twin {
 public:
  Twin(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
       const Config& config);
  ~Twin();
  Twin(const Twin&) = delete;
  Twin& operator=(const Twin&) = delete;

  // Starts a new episode: initial process state, robot at home (rail at 0), human at the desk,
  // the human's random stream seeded with `seed`.
  void Reset(uint64_t seed);
  // Starts a new episode as Reset(seed) does, under `conditions` instead of the config's.
  void Reset(uint64_t seed, const TwinConditions& conditions);

  // Writes the complete state into `out` (reusing its memory). The twin is unchanged.
  void Snapshot(TwinState* out) const;
  TwinState Snapshot() const;

  // Restores an exact copy of `state`: the twin's future is the one `state` had.
  void Restore(const TwinState& state);

  // Restores `state` with a new human future: the present is the same (robot, line, where the
  // human is and the task it is doing), but the human's random stream is reseeded with
  // `human_seed` and its per-episode task weights are re-drawn from their configured ranges,
  // so everything the human decides from now on is drawn anew and the fork cannot read the
  // episode's true draws.
  void Fork(const TwinState& state, uint64_t human_seed);

  // Starts `plan` (a motion plan made by PlanFor in the current state); Wait (no segments)
  // does nothing.
  void StartAction(MotionPlan plan);
  // Plans and starts `action` (must be valid).
  void StartAction(int action) { StartAction(PlanFor(action)); }

  // Advances one control tick (config env.control_dt): human, SSM, speed override, robot.
  void Tick();

  // Requests a protective stop from outside the SSM (as a safety controller's stop input, e.g.
  // for commissioning): while requested the override ramps to 0 as for a stop the SSM commands.
  void RequestStop(bool requested) { s_.stop_requested = requested; }
  bool stop_requested() const { return s_.stop_requested; }

  // Returns the motion plan `action` would follow from the current state.
  MotionPlan PlanFor(int action) const;

  // Puts the human in `zone`, working there for `seconds` (for tests and what-if scenarios).
  void HoldHuman(int zone, double seconds);

  // Replaces the human's state with `h` (what-if simulation: the belief planner's forks).
  void SetHuman(const HumanState& h);

  // Returns the separation between the human volume and the robot (links, tool, payload), m.
  double ComputeSeparation() const;

  // What-if simulation (the rollout planner past its safety window): from now until the next
  // Reset, Restore or Fork the robot ignores the human, moving at full speed without computing
  // the separation, so no halt, slowdown or proximity is counted. Kinematic mode only (throws
  // std::logic_error in dynamic mode). Never used to evaluate an episode.
  void BypassSsm();
  bool ssm_bypassed() const { return ssm_bypassed_; }

  // Returns how many ticks skipped the SSM distance (env.skip_free_ticks), for benchmarks.
  long skipped_ticks() const { return skipped_ticks_; }

  // Returns the human volume as a box.
  Aabb HumanBox() const;

  // Returns whether an action's trajectory is in progress.
  bool busy() const { return s_.busy; }
  double time() const { return s_.time; }
  double speed_override() const { return s_.override; }
  // The last SSM tick's robot speed towards the human (m/s, measured at the closest point;
  // iso15066_speed only, else 0) and the protective separation distance S_p it implied.
  double approach_speed() const { return s_.approach_speed; }
  double protective_distance() const { return s_.protective_distance; }
  double separation() const {
    Settle();
    return s_.separation;
  }
  bool physics_fault() const { return s_.fault; }
  int current_action() const { return s_.busy ? s_.plan.action : kWait; }
  const Segment* current_segment() const { return s_.busy ? &s_.plan.segments[s_.seg] : nullptr; }
  double rail_x() const { return s_.q_ref[0]; }
  const JointVector& q_ref() const { return s_.q_ref; }
  void TcpPosition(double tcp[3]) const;
  Payload payload() const { return s_.payload; }
  int mounted_tool() const { return s_.mounted_tool; }
  bool crate_away(int type) const { return s_.crate_away[type]; }

  const ProcessState& state() const { return s_.process; }
  const HumanState& human() const { return s_.human; }
  const Human& human_fsm() const { return human_; }
  const Process& process() const { return process_; }
  const Ssm& ssm() const { return ssm_; }
  const Planner& planner() const { return *planner_; }
  const CellModel& cell() const { return *cell_; }
  // The shared model and motion planner, for making more twins of the same cell.
  const std::shared_ptr<const CellModel>& shared_cell() const { return cell_; }
  const std::shared_ptr<const Planner>& shared_planner() const { return planner_; }
  // The config the twin was made with; the human's and SSM's parameters in force are conditions().
  const Config& config() const { return config_; }
  const TwinConditions& conditions() const { return s_.conditions; }
  const TwinCounters& counters() const { return s_.counters; }
  const mjModel* model() const { return cell_->model(); }
  const mjData* data() const {
    Settle();
    return data_;
  }

 private:
  // rebuilds the SSM and the human for `conditions` where they differ from the current ones
  void UseConditions(const TwinConditions& conditions);
  // reads ssm.stopping_table (iso15066_speed), checked against the config's stop ramp and masses
  void LoadStopping();
  // the SSM of `ssm` with the twin's stopping model
  Ssm MakeSsm(const SsmConfig& ssm) const;

  // lazy work of skipped ticks (kinematic mode): the pose and separation a read needs are
  // brought up to date first, so every read sees what ticking every step would have given
  void Settle() const;
  void SettlePose() const;
  // the separation at the current pose; with `closest`, also the closest robot geom and points
  struct Closest {
    int geom = -1;
    double robot[3] = {}, human[3] = {};
  };
  double SeparationAtPose(Closest* closest = nullptr) const;
  // the robot's motion towards the human at `closest` (speed-dependent SSM)
  SsmMotion Approach(const Closest& closest, double separation) const;
  // the reference joint velocity at override 1
  JointVector UnitVelocity() const;
  // the velocity of world point `x` of robot body `body` under joint velocity `qd`
  void PointVelocity(int body, const double x[3], const JointVector& qd, double v[3]) const;
  // the model mj_step runs with: the cell's, or its copy with the carried payload's mass
  const mjModel* PhysicsModel() const;
  // whether a bound proves this tick's separation keeps the robot in the free zone and cannot
  // lower the episode's minimum separation
  bool CanSkipSsm() const;
  // forgets the free-zone certificate (the robot's geometry or the human jumped)
  void Uncertify() { certificate_.valid = false; }
  // the tick of a robot whose separation is not computed (skipped or bypassed)
  void TickWithoutSsm(double dt);
  void Advance(double dtau);
  void ApplyEvent(const Segment& seg);
  void SetPose();
  void SetPose(const JointVector& q);
  void StepPhysics(double dt);

  // immutable after construction
  std::shared_ptr<const CellModel> cell_;
  std::shared_ptr<const Planner> planner_;
  Config config_;
  Process process_;
  std::shared_ptr<const HumanTrace> trace_;  // human.source: trace
  // built from the current episode's conditions (s_.conditions)
  Ssm ssm_;
  Human human_;
  TwinConditions built_;
  int substeps_ = 1;
  double servo_lead_[kRobotDof] = {};
  // iso15066_speed with ssm.stopping_table: the commissioned stopping model (else the ramp's)
  std::shared_ptr<const StoppingModel> stopping_;
  double stopping_t_stop_ = 0;  // the ssm.t_stop the table was measured with
  // dynamic mode with payload masses: the cell model with each payload's mass (null: the cell's)
  struct ModelDeleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  std::array<std::unique_ptr<mjModel, ModelDeleter>, kNumPayloads> payload_model_;
  // per MuJoCo joint: its index in JointVector, or -1 for a joint that is not the robot's
  std::vector<int> robot_joint_;

  // per robot joint: how far any point of the SSM geometry (links, tool, payload) can move per
  // unit of that joint's motion, m/rad or m/m (a pose-independent bound)
  JointVector reach_{};

  // the state
  TwinLogic s_;
  mjData* data_ = nullptr;

  // not state (never changes a result, only saves work): the last exact separation with the
  // joints and human position it was computed at, and what skipped ticks left to do
  struct FreeZoneCertificate {
    bool valid = false;
    double separation = 0;
    JointVector q{};
    Point2 human{};
  };
  FreeZoneCertificate certificate_;
  bool pose_stale_ = false;        // data_ lags q_ref
  bool separation_stale_ = false;  // s_.separation lags: it is the one at separation_q_
  JointVector separation_q_{};
  long skipped_ticks_ = 0;
  bool ssm_bypassed_ = false;  // what-if only; Reset, Restore and Fork clear it
};

}  // namespace hrc

#endif  // HRC_TWIN_TWIN_H_
