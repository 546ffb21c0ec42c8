// The digital twin of the cell: process, human, robot motion and SSM advanced tick by tick.
// Knows nothing of learning or rendering. Its whole state is a value (TwinState, twin_state.h) that
// can be copied, saved and restored (docs/DESIGN.md#state-as-a-value).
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
#include "hrc/twin/separation.h"
#include "hrc/twin/ssm.h"
#include "hrc/twin/twin_state.h"

namespace hrc {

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
  int current_action() const { return s_.busy ? s_.plan.action : process_.cell().wait_action(); }
  const Segment* current_segment() const { return s_.busy ? &s_.plan.segments[s_.seg] : nullptr; }
  double rail_x() const { return s_.q_ref[0]; }
  const JointVector& q_ref() const { return s_.q_ref; }
  void TcpPosition(double tcp[3]) const;
  Payload payload() const { return s_.payload; }
  int mounted_tool() const { return s_.mounted_tool; }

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
  // twin.cc: the tick loop
  // rebuilds the SSM and the human for `conditions` where they differ from the current ones
  void UseConditions(const TwinConditions& conditions);
  // reads ssm.stopping_table (for a model whose registry row reads it), checked against the
  // config's stop ramp and masses
  void LoadStopping();
  // the SSM of `ssm` with the twin's stopping model
  Ssm MakeSsm(const SsmConfig& ssm) const;
  void Advance(double dtau);
  void ApplyEvent(const Segment& seg);
  void SetPose();
  void SetPose(const JointVector& q);
  // the model mj_step runs with: the cell's, or its copy with the carried payload's mass
  const mjModel* PhysicsModel() const;
  void StepPhysics(double dt);

  // separation.cc: separation and approach kinematics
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

  // free_zone.cc: the free-zone certificate
  // fills reach_ (at construction)
  void ComputeReach();
  // whether a bound proves this tick's separation keeps the robot in the free zone and cannot
  // lower the episode's minimum separation
  bool CanSkipSsm() const;
  // forgets the free-zone certificate (the robot's geometry or the human jumped)
  void Uncertify() { certificate_.valid = false; }
  // the tick of a robot whose separation is not computed (skipped or bypassed)
  void TickWithoutSsm(double dt);
  // lazy work of skipped ticks (kinematic mode): the pose and separation a read needs are
  // brought up to date first, so every read sees what ticking every step would have given
  void Settle() const;
  void SettlePose() const;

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
  // a model that reads ssm.stopping_table, with one: the commissioned stopping model (else the
  // ramp's)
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
