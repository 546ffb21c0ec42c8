// The twin's tick loop: construction, episodes (Reset, Snapshot, Restore, Fork), actions and their
// process events, and Tick (human, SSM, speed override, robot). The separation is in
// separation.cc, the free-zone certificate that skips it in free_zone.cc, the state's byte format
// in twin_state.cc.
#include "hrc/twin/twin.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hrc/twin/ssm_law.h"
#include "hrc/twin/stopping.h"

namespace hrc {

Twin::Twin(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
           const Config& config)
    : cell_(std::move(cell)),
      planner_(std::move(planner)),
      config_(config),
      process_(cell_->cell_ptr(), config.process, config.human),
      trace_(config.human_source.source == HumanSource::kTrace
                 ? HumanTrace::Load(config.human_source.trace, cell_->layout(), cell_->cell())
                 : nullptr),
      ssm_(config.ssm),
      human_(config.human, process_, cell_->layout(), trace_),
      built_{config.human, config.ssm} {
  const mjModel* m = cell_->model();
  LoadStopping();
  s_.conditions = built_;
  if (stopping_) ssm_ = MakeSsm(built_.ssm);
  // the payloads' masses, simulated in dynamic mode only
  if (config_.env.physics == Physics::kDynamic) {
    for (int i = 1; i < kNumPayloads; ++i) {  // geom_payload[i - 1] is payload i's geom
      const double mass = PayloadMass(config_.process, kPayloads[i]);
      if (mass > 0) payload_model_[i].reset(cell_->CopyWithPayload(i - 1, mass));
    }
  }
  robot_joint_.assign(m->njnt, -1);
  for (int i = 0; i < kRobotDof; ++i) robot_joint_[m->dof_jntid[cell_->dof_adr[i]]] = i;
  data_ = mj_makeData(m);
  // a control tick is a whole number of physics steps
  const double steps = config_.env.control_dt / m->opt.timestep;
  substeps_ = static_cast<int>(std::lround(steps));
  if (substeps_ < 1 || std::abs(steps - substeps_) > 1e-6 * steps) {
    mj_deleteData(data_);
    char buf[160];
    std::snprintf(buf, sizeof(buf),
                  ": option timestep=%g must divide env.control_dt=%g (a control tick is a whole "
                  "number of physics steps)",
                  m->opt.timestep, config_.env.control_dt);
    throw ModelError(cell_->source() + buf);
  }
  for (int i = 0; i < kRobotDof; ++i) {
    const mjtNum* bias = m->actuator_biasprm + mjNBIAS * cell_->actuator[i];
    servo_lead_[i] = bias[1] != 0 ? bias[2] / bias[1] : 0;  // kv / kp
  }
  ComputeReach();
}

Twin::~Twin() { mj_deleteData(data_); }

void Twin::LoadStopping() {
  const std::string& path = config_.ssm_stopping.table;
  if (path.empty() || !SsmLawOf(config_.ssm.model).reads_stopping_table) return;
  const std::vector<StopMeasurement> rows = ReadStoppingTable(path);
  // the table holds for the stop ramp and the masses it was measured with
  stopping_t_stop_ = rows.front().t_stop_s;
  for (const StopMeasurement& r : rows) {
    char buf[400];
    if (std::abs(r.t_stop_s - rows.front().t_stop_s) > 1e-9) {
      std::snprintf(buf, sizeof(buf),
                    ": rows measured with t_stop_s %g and %g (one stop ramp "
                    "per table)",
                    rows.front().t_stop_s, r.t_stop_s);
      throw ConfigError(path + buf);
    }
    const double mass = PayloadMass(config_.process, r.payload);
    if (r.payload != Payload::kNone && std::abs(r.mass_kg - mass) > 1e-5 * std::max(1.0, mass)) {
      std::snprintf(buf, sizeof(buf),
                    ": payload %s was measured at %g kg, but %s is %g; "
                    "re-measure (hrc_commission) or set %s=%g",
                    PayloadName(r.payload), r.mass_kg, PayloadMassKey(r.payload), mass,
                    PayloadMassKey(r.payload), r.mass_kg);
      throw ConfigError(path + buf);
    }
  }
  stopping_ = std::make_shared<const StoppingModel>(FitStopping(rows, path));
}

Ssm Twin::MakeSsm(const SsmConfig& ssm) const {
  if (!stopping_) return Ssm(ssm);
  if (std::abs(ssm.t_stop - stopping_t_stop_) > 1e-9) {
    char buf[300];
    std::snprintf(buf, sizeof(buf),
                  ": measured with ssm.t_stop=%g, but the episode's ssm.t_stop is "
                  "%g; re-measure (hrc_commission) or keep ssm.t_stop at %g",
                  stopping_t_stop_, ssm.t_stop, stopping_t_stop_);
    throw ConfigError(config_.ssm_stopping.table + buf);
  }
  return Ssm(ssm, *stopping_);
}

void Twin::UseConditions(const TwinConditions& conditions) {
  s_.conditions = conditions;
  if (conditions == built_) return;
  ssm_ = MakeSsm(conditions.ssm);
  human_ = Human(conditions.human, process_, cell_->layout(), trace_);
  built_ = conditions;
}

void Twin::Reset(uint64_t seed) { Reset(seed, TwinConditions{config_.human, config_.ssm}); }

void Twin::Reset(uint64_t seed, const TwinConditions& conditions) {
  const mjModel* m = model();
  mj_resetData(m, data_);
  s_ = TwinLogic();
  UseConditions(conditions);
  s_.process = process_.Initial();
  human_.Reset(s_.process, seed, &s_.human);
  s_.mounted_tool = s_.process.tool();
  s_.q_ref = planner_->Home(0);
  for (int i = 0; i < kRobotDof; ++i) {
    data_->qpos[cell_->qpos_adr[i]] = s_.q_ref[i];
    data_->ctrl[cell_->actuator[i]] = s_.q_ref[i];
  }
  mj_forward(m, data_);
  pose_stale_ = separation_stale_ = false;
  ssm_bypassed_ = false;
  Uncertify();
  s_.separation = ComputeSeparation();
  s_.counters.min_separation = s_.separation;
}

void Twin::Snapshot(TwinState* out) const {
  Settle();
  out->logic = s_;
  out->physics.Save(model(), data_);
}

TwinState Twin::Snapshot() const {
  TwinState out;
  Snapshot(&out);
  return out;
}

void Twin::Restore(const TwinState& state) {
  state.physics.Restore(model(), data_);
  s_ = state.logic;
  UseConditions(state.logic.conditions);
  pose_stale_ = separation_stale_ = false;
  ssm_bypassed_ = false;
  Uncertify();
}

void Twin::BypassSsm() {
  if (config_.env.physics != Physics::kKinematic) {
    throw std::logic_error("Twin::BypassSsm: what-if simulation runs in kinematic mode only");
  }
  ssm_bypassed_ = true;
  s_.override = 1;
}

void Twin::Fork(const TwinState& state, uint64_t human_seed) {
  Restore(state);
  s_.human.rng.Seed(human_seed);
  human_.DrawWeights(&s_.human);
  human_.KeyTaskStreams(human_seed, &s_.human);
}

void Twin::HoldHuman(int zone, double seconds) {
  human_.Hold(zone, seconds, &s_.human);
  Uncertify();
}

void Twin::SetHuman(const HumanState& h) {
  s_.human = h;
  Uncertify();
}

MotionPlan Twin::PlanFor(int action) const {
  return planner_->Plan(action, process_.Variant(s_.process, action), s_.q_ref[0]);
}

void Twin::StartAction(MotionPlan plan) {
  if (plan.segments.empty()) return;
  s_.plan = std::move(plan);
  s_.seg = 0;
  s_.seg_t = 0;
  s_.busy = true;
}

void Twin::ApplyEvent(const Segment& seg) {
  Uncertify();  // the payload or tool, so the SSM geometry, may change
  if (seg.visit < 0) return;
  const VisitDef& visit =
      process_.cell().action(s_.plan.action).variants[seg.variant].visits[seg.visit];
  process_.ApplyVisit(&s_.process, s_.plan.action, seg.variant, seg.visit);
  if (visit.payload >= 0) s_.payload = kPayloads[visit.payload];
  if (visit.tool_op == ToolOp::kDetach) s_.mounted_tool = -1;
  if (visit.tool_op == ToolOp::kAttach) {
    s_.mounted_tool = visit.tool;
    s_.process.v[0] = visit.tool;
  }
}

void Twin::Advance(double dtau) {
  s_.seg_t += dtau;
  const std::vector<Segment>& segments = s_.plan.segments;
  while (s_.busy && s_.seg_t >= segments[s_.seg].duration) {
    s_.seg_t -= segments[s_.seg].duration;
    ApplyEvent(segments[s_.seg]);
    if (++s_.seg == static_cast<int>(segments.size())) {
      s_.busy = false;
      s_.q_ref = segments.back().q1;
      s_.qd_ref = {};
      return;
    }
  }
  const Segment& seg = segments[s_.seg];
  double s, sdot;
  seg.Profile(s_.seg_t, &s, &sdot);
  for (int i = 0; i < kRobotDof; ++i) {
    double delta = seg.q1[i] - seg.q0[i];
    s_.q_ref[i] = seg.q0[i] + s * delta;
    s_.qd_ref[i] = sdot * s_.override * delta;
  }
}

void Twin::SetPose() { SetPose(s_.q_ref); }

void Twin::SetPose(const JointVector& q) {
  for (int i = 0; i < kRobotDof; ++i) data_->qpos[cell_->qpos_adr[i]] = q[i];
  cell_->RobotKinematics(data_);  // the rest of the cell does not move with the robot
}

const mjModel* Twin::PhysicsModel() const {
  const mjModel* m = payload_model_[PayloadIndex(s_.payload)].get();
  return m ? m : model();
}

void Twin::StepPhysics(double dt) {
  const mjModel* m = PhysicsModel();
  const double h = dt / substeps_;
  for (int k = 0; k < substeps_; ++k) {
    if (s_.busy) Advance(h * s_.override);
    // position servos with velocity lead; gravity and Coriolis from the previous step
    for (int i = 0; i < kRobotDof; ++i) {
      data_->ctrl[cell_->actuator[i]] = s_.q_ref[i] + servo_lead_[i] * s_.qd_ref[i];
    }
    for (int i = 0; i < m->nv; ++i) data_->qfrc_applied[i] = data_->qfrc_bias[i];
    mj_step(m, data_);
    ++s_.counters.physics_steps;
  }
  if (data_->warning[mjWARN_BADQACC].number > 0 || data_->warning[mjWARN_BADQPOS].number > 0 ||
      !std::isfinite(data_->qpos[cell_->qpos_adr[1]])) {
    s_.fault = true;
  }
}

void Twin::Tick() {
  const double dt = config_.env.control_dt;
  TwinCounters& c = s_.counters;
  s_.time += dt;
  ++c.ticks;
  human_.Step(dt, &s_.process, &s_.human);

  if (ssm_bypassed_) {
    TickWithoutSsm(dt);
    return;
  }
  if (CanSkipSsm()) {
    // the separation stays in the free zone and above the episode's minimum: the override stays
    // exactly 1 and no counter changes
    ++skipped_ticks_;
    TickWithoutSsm(dt);
    return;
  }

  // SSM: separation at the current pose (and, for a model that reads it, the robot's speed
  // towards the human) sets the override through the model's law, with ramp limits
  SettlePose();
  SsmMotion motion;  // at rest, no payload: what a law that ignores the motion is given
  if (ssm_.speed_dependent()) {
    Closest closest;
    s_.separation = SeparationAtPose(&closest);
    motion = Approach(closest, s_.separation);
    s_.approach_speed = motion.speed;
  } else {
    s_.separation = SeparationAtPose();
  }
  s_.protective_distance = ssm_.ProtectiveDistance(motion.speed, motion.payload);
  separation_stale_ = false;
  certificate_ = {true, s_.separation, s_.q_ref, s_.human.position};
  const double before = s_.override;
  const double target = s_.stop_requested ? 0 : ssm_.TargetOverride(s_.separation, motion);
  s_.override = ssm_.Ramp(s_.override, target, dt);
  c.min_separation = std::min(c.min_separation, s_.separation);
  if (s_.busy) {
    if (s_.override <= 0 && before > 0) ++c.halts;
    if (s_.override <= 0) {
      c.halted_s += dt;
    } else if (s_.override < 1) {
      c.slowed_s += dt;
    }
    c.proximity_s += ssm_.Proximity(s_.separation, motion) * dt;
  }

  // robot: exact tracking (kinematic) or servos under mj_step (dynamic)
  if (config_.env.physics == Physics::kDynamic) {
    StepPhysics(dt);
  } else if (s_.busy && s_.override > 0) {
    const JointVector before_q = s_.q_ref;
    Advance(dt * s_.override);
    if (s_.q_ref != before_q) SetPose();  // dwells do not move the robot
  }
}

void Twin::TcpPosition(double tcp[3]) const {
  SettlePose();
  mju_copy3(tcp, data_->site_xpos + 3 * cell_->tcp_site);
}

}  // namespace hrc
