#include "hrc/twin/twin.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "hrc/base/byte_io.h"
#include "hrc/twin/stopping.h"

namespace hrc {
namespace {

// mjData's info header: the scalars before its buffer pointers (sizes, warnings, time, ...)
constexpr size_t kInfoHeader = offsetof(mjData, buffer);

}  // namespace

Capsule GeomCapsule(const mjModel* m, const mjData* d, int g) {
  const mjtNum* p = d->geom_xpos + 3 * g;
  const mjtNum* r = d->geom_xmat + 9 * g;
  const mjtNum* size = m->geom_size + 3 * g;
  int axis = 2;
  double half = 0, radius = 0;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      radius = size[0];
      break;
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER:
      radius = size[0];
      half = size[1];
      break;
    default: {  // box: longest axis, radius covering the cross-section
      axis = size[0] >= size[1] ? (size[0] >= size[2] ? 0 : 2) : (size[1] >= size[2] ? 1 : 2);
      half = size[axis];
      double s2 = 0;
      for (int i = 0; i < 3; ++i) s2 += i == axis ? 0 : size[i] * size[i];
      radius = std::sqrt(s2);
    }
  }
  Capsule c;
  for (int i = 0; i < 3; ++i) {
    double a = r[3 * i + axis];
    c.p0[i] = p[i] - half * a;
    c.p1[i] = p[i] + half * a;
  }
  c.radius = radius;
  return c;
}

PhysicsState::PhysicsState(const PhysicsState& other) { *this = other; }

PhysicsState& PhysicsState::operator=(const PhysicsState& other) {
  if (this == &other) return *this;
  if (!other.data_) {
    mj_deleteData(data_);
    data_ = nullptr;
    model_ = nullptr;
  } else {
    Save(other.model_, other.data_);
  }
  return *this;
}

PhysicsState::PhysicsState(PhysicsState&& other) noexcept
    : model_(other.model_), data_(other.data_) {
  other.data_ = nullptr;
}

PhysicsState& PhysicsState::operator=(PhysicsState&& other) noexcept {
  std::swap(model_, other.model_);
  std::swap(data_, other.data_);
  return *this;
}

PhysicsState::~PhysicsState() { mj_deleteData(data_); }

void PhysicsState::Save(const mjModel* m, const mjData* d) {
  if (data_ && model_ != m) {
    mj_deleteData(data_);
    data_ = nullptr;
  }
  model_ = m;
  data_ = mj_copyData(data_, m, d);
}

void PhysicsState::Restore(const mjModel* m, mjData* d) const {
  if (!data_ || data_->nbuffer != d->nbuffer || data_->nstack != d->nstack) {
    throw std::invalid_argument("twin state: the physics state is empty or for another model");
  }
  mj_copyData(d, m, data_);
}

std::string PhysicsState::ToBytes() const {
  if (!data_) return std::string();
  std::string bytes(kInfoHeader + data_->nbuffer, '\0');
  std::memcpy(bytes.data(), data_, kInfoHeader);
  std::memcpy(bytes.data() + kInfoHeader, data_->buffer, data_->nbuffer);
  return bytes;
}

void PhysicsState::FromBytes(const mjModel* m, const std::string& bytes) {
  if (data_ && model_ != m) {
    mj_deleteData(data_);
    data_ = nullptr;
  }
  model_ = m;
  if (!data_) data_ = mj_makeData(m);
  const size_t need = kInfoHeader + data_->nbuffer;
  mjData header;
  if (bytes.size() == need) std::memcpy(&header, bytes.data(), kInfoHeader);
  if (bytes.size() != need || header.nbuffer != data_->nbuffer || header.nstack != data_->nstack) {
    throw std::invalid_argument("twin state: the physics state is for another model (" +
                                std::to_string(bytes.size()) + " bytes, this model needs " +
                                std::to_string(need) + ")");
  }
  // the info header holds no pointers; the buffer holds every array of mjData
  std::memcpy(data_, bytes.data(), kInfoHeader);
  std::memcpy(data_->buffer, bytes.data() + kInfoHeader, data_->nbuffer);
}

Twin::Twin(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
           const Config& config)
    : cell_(std::move(cell)),
      planner_(std::move(planner)),
      config_(config),
      process_(config.process),
      trace_(config.human_source.source == HumanSource::kTrace
                 ? HumanTrace::Load(config.human_source.trace, cell_->layout())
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
  // reach of each joint over the SSM geometry: for a hinge, the distance from its anchor to any
  // point of a geom's bounding capsule below it, bounded by the chain of body offsets (triangle
  // inequality, so it holds in every pose); a slide moves every point by its own travel
  std::vector<int> geoms = cell_->robot_geoms;
  for (int g : cell_->geom_tool) geoms.push_back(g);
  for (int g : cell_->geom_payload) geoms.push_back(g);
  mj_forward(m, data_);
  for (int i = 0; i < kRobotDof; ++i) {
    const int j = m->dof_jntid[cell_->dof_adr[i]];
    if (m->jnt_type[j] == mjJNT_SLIDE) {
      reach_[i] = 1;
      continue;
    }
    const int body = m->jnt_bodyid[j];
    for (int g : geoms) {
      const Capsule c = GeomCapsule(m, data_, g);
      const double extent = 0.5 * mju_dist3(c.p0, c.p1) + c.radius;
      double chain = mju_norm3(m->jnt_pos + 3 * j) + mju_norm3(m->geom_pos + 3 * g) + extent;
      int b = m->geom_bodyid[g];
      while (b != body && b > 0) {
        chain += mju_norm3(m->body_pos + 3 * b);
        b = m->body_parentid[b];
      }
      if (b == body) reach_[i] = std::max(reach_[i], chain);
    }
  }
}

Twin::~Twin() { mj_deleteData(data_); }

void Twin::LoadStopping() {
  const std::string& path = config_.ssm_stopping.table;
  if (config_.ssm.model != SsmModel::kIso15066Speed || path.empty()) return;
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
  s_.mounted_tool = s_.process.tool;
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
  return planner_->Plan(action, s_.process, s_.q_ref[0], process_.CrateToShip(s_.process));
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
  ProcessState& state = s_.process;
  switch (seg.event) {
    case SegmentEvent::kPickPiece:
      process_.PickPiece(&state, seg.arg);
      s_.payload = Payload::kPiece;
      break;
    case SegmentEvent::kPlacePiece:
      process_.PlacePiece(&state, seg.arg, seg.arg2);
      s_.payload = Payload::kNone;
      break;
    case SegmentEvent::kPickBox:
      process_.PickBox(&state, seg.arg);
      s_.payload = Payload::kBox;
      break;
    case SegmentEvent::kPlaceBox:
      process_.PlaceBoxInCrate(&state, seg.arg);
      s_.payload = Payload::kNone;
      break;
    case SegmentEvent::kPickCrate:
    case SegmentEvent::kPickEmptyCrate:
      s_.crate_away[seg.arg] = true;
      s_.payload = Payload::kCrate;
      break;
    case SegmentEvent::kShipCrate:
      process_.ShipCrate(&state, seg.arg);
      s_.payload = Payload::kNone;
      break;
    case SegmentEvent::kPlaceCrate:
      s_.crate_away[seg.arg] = false;
      s_.payload = Payload::kNone;
      break;
    case SegmentEvent::kDetachTool:
      s_.mounted_tool = kNoTool;
      break;
    case SegmentEvent::kAttachTool:
      s_.mounted_tool = seg.arg;
      state.tool = seg.arg;
      break;
    case SegmentEvent::kNone:
      break;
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

  // SSM: separation at the current pose (and for iso15066_speed the robot's speed towards the
  // human) sets the override, with ramp limits
  SettlePose();
  SsmMotion motion;
  if (ssm_.speed_dependent()) {
    Closest closest;
    s_.separation = SeparationAtPose(&closest);
    motion = Approach(closest, s_.separation);
    s_.approach_speed = motion.speed;
    s_.protective_distance = ssm_.ProtectiveDistance(motion.speed, motion.payload);
  } else {
    s_.separation = SeparationAtPose();
    s_.protective_distance = ssm_.ProtectiveDistance();
  }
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

void Twin::TickWithoutSsm(double dt) {
  // only the robot's reference moves; its pose and the separation are computed when something
  // reads them
  separation_stale_ = true;
  separation_q_ = s_.q_ref;  // a tick measures the separation before the robot advances
  if (s_.busy) {
    const JointVector before_q = s_.q_ref;
    Advance(dt * s_.override);
    if (s_.q_ref != before_q) pose_stale_ = true;
  }
}

Aabb Twin::HumanBox() const {
  const Point2& p = s_.human.position;
  const Point3& half = cell_->layout().human_half;
  return Aabb{{p[0], p[1], half[2]}, {half[0], half[1], half[2]}};
}

bool Twin::CanSkipSsm() const {
  if (!config_.env.skip_free_ticks || config_.env.physics != Physics::kKinematic ||
      !certificate_.valid || s_.override != 1.0 || s_.stop_requested) {
    return false;
  }
  // how far the robot's geometry and the human box may have moved since the certificate
  double moved = std::hypot(s_.human.position[0] - certificate_.human[0],
                            s_.human.position[1] - certificate_.human[1]);
  for (int i = 0; i < kRobotDof; ++i)
    moved += reach_[i] * std::abs(s_.q_ref[i] - certificate_.q[i]);
  // a margin far above rounding keeps the bound conservative
  const double bound = certificate_.separation - moved - 1e-9;
  if (ssm_.speed_dependent()) {
    // at override 1 no point of the robot moves faster than the joints' reach allows
    const JointVector qd = UnitVelocity();
    double speed = 0;
    for (int i = 0; i < kRobotDof; ++i) speed += reach_[i] * std::abs(qd[i]);
    if (bound < ssm_.SlowDistance({speed, speed, s_.payload})) return false;
  }
  return bound >= ssm_.SlowDistance() && bound >= s_.counters.min_separation;
}

void Twin::SettlePose() const {
  if (!pose_stale_) return;
  // a Twin is driven by one thread; settling only computes what ticking would have stored
  Twin* self = const_cast<Twin*>(this);
  self->SetPose();
  self->pose_stale_ = false;
}

void Twin::Settle() const {
  if (!separation_stale_ && !pose_stale_) return;
  Twin* self = const_cast<Twin*>(this);
  if (separation_stale_) {
    // the stored separation is the one of the last tick: at the pose before its advance
    self->SetPose(separation_q_);
    self->s_.separation = SeparationAtPose();
    self->separation_stale_ = false;
    self->pose_stale_ = separation_q_ != s_.q_ref;
  }
  SettlePose();
}

double Twin::ComputeSeparation() const {
  SettlePose();
  return SeparationAtPose();
}

double Twin::SeparationAtPose(Closest* closest) const {
  const mjModel* m = model();
  const Aabb box = HumanBox();
  double best = 1e9;
  auto consider = [&](int g) {
    Capsule c = GeomCapsule(m, data_, g);
    // cheap lower bound from the capsule's bounding sphere
    double mid[3], half2 = 0;
    for (int i = 0; i < 3; ++i) {
      mid[i] = 0.5 * (c.p0[i] + c.p1[i]);
      half2 += 0.25 * (c.p1[i] - c.p0[i]) * (c.p1[i] - c.p0[i]);
    }
    if (PointAabbDistance(mid, box) - std::sqrt(half2) - c.radius >= best) return;
    if (!closest) {
      best = std::min(best, CapsuleAabbDistance(c, box));
      return;
    }
    double robot[3], human[3];
    const double d = CapsuleAabbClosest(c, box, robot, human);
    if (d < best || closest->geom < 0) {
      best = std::min(best, d);
      closest->geom = g;
      mju_copy3(closest->robot, robot);
      mju_copy3(closest->human, human);
    }
  };
  for (int g : cell_->robot_geoms) consider(g);
  if (s_.mounted_tool != kNoTool) consider(cell_->geom_tool[s_.mounted_tool]);
  switch (s_.payload) {
    case Payload::kPiece:
      consider(cell_->geom_payload[0]);
      break;
    case Payload::kBox:
      consider(cell_->geom_payload[1]);
      break;
    case Payload::kCrate:
      consider(cell_->geom_payload[2]);
      break;
    case Payload::kNone:
      break;
  }
  return best;
}

JointVector Twin::UnitVelocity() const {
  JointVector qd{};
  if (!s_.busy) return qd;
  const Segment& seg = s_.plan.segments[s_.seg];
  double s, sdot;
  seg.Profile(s_.seg_t, &s, &sdot);
  for (int i = 0; i < kRobotDof; ++i) qd[i] = sdot * (seg.q1[i] - seg.q0[i]);
  return qd;
}

void Twin::PointVelocity(int body, const double x[3], const JointVector& qd, double v[3]) const {
  const mjModel* m = model();
  mju_zero3(v);
  for (int b = body; b > 0; b = m->body_parentid[b]) {
    for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      const int i = robot_joint_[j];
      if (i < 0) continue;
      const mjtNum* axis = data_->xaxis + 3 * j;
      if (m->jnt_type[j] == mjJNT_SLIDE) {
        mju_addToScl3(v, axis, qd[i]);
        continue;
      }
      // a hinge: axis x (x - anchor)
      double r[3], w[3];
      mju_sub3(r, x, data_->xanchor + 3 * j);
      mju_cross(w, axis, r);
      mju_addToScl3(v, w, qd[i]);
    }
  }
}

SsmMotion Twin::Approach(const Closest& closest, double separation) const {
  SsmMotion motion;
  motion.payload = s_.payload;
  if (closest.geom < 0 || !s_.busy) return motion;
  // the joint velocity at override 1, and the measured one: the reference's (kinematic: exact
  // tracking) or the joints' (dynamic)
  const JointVector unit = UnitVelocity();
  JointVector now{};
  for (int i = 0; i < kRobotDof; ++i) {
    now[i] = config_.env.physics == Physics::kDynamic ? data_->qvel[cell_->dof_adr[i]]
                                                      : s_.override * unit[i];
  }
  // the speed of the closest robot point along the direction to the human; moving away counts
  // as 0, and where the robot touches the human every direction counts (the full speed)
  double n[3];
  mju_sub3(n, closest.human, closest.robot);
  const double length = mju_normalize3(n);
  const int body = model()->geom_bodyid[closest.geom];
  auto towards = [&](const JointVector& qd) {
    double v[3];
    PointVelocity(body, closest.robot, qd, v);
    return separation > 0 && length > 0 ? std::max(0.0, mju_dot3(v, n)) : mju_norm3(v);
  };
  motion.unit_speed = towards(unit);
  motion.speed = towards(now);
  return motion;
}

void Twin::TcpPosition(double tcp[3]) const {
  SettlePose();
  mju_copy3(tcp, data_->site_xpos + 3 * cell_->tcp_site);
}

namespace {

// format tags: v1 wrote TwinLogic's members as this build's memory (read back by builds of the
// same layout only, checked by its size); v2 writes them field by field (byte_io.h)
constexpr uint64_t kTwinStateTagV1 = 0x48524354574e0001ULL;      // "HRCTWN" v1
constexpr uint64_t kTwinStateTagFields = 0x48524354574e0002ULL;  // "HRCTWN" v2
// of the field lists (byte_io.h): 2 adds TwinLogic's stop request, approach speed and S_p
constexpr uint32_t kTwinFieldsVersion = 2;

// TwinLogic as format v1 knew it (before field format 2's members): its size tells a v1 writer
// of this layout
struct TwinLogicV1 {
  TwinConditions conditions;
  ProcessState process;
  HumanState human;
  double time, override, separation;
  bool busy, fault;
  MotionPlan plan;
  int seg;
  double seg_t;
  JointVector q_ref, qd_ref;
  Payload payload;
  int mounted_tool;
  std::array<bool, 2> crate_away;
  TwinCounters counters;
};

// reads version 1 bytes: the members as this build lays them out in memory
TwinLogic GetLogicV1(ByteReader* r) {
  TwinLogic s;
  s.conditions = r->Get<TwinConditions>();
  s.process = r->Get<ProcessState>();
  s.human = r->Get<HumanState>();
  s.time = r->Get<double>();
  s.override = r->Get<double>();
  s.separation = r->Get<double>();
  s.busy = r->Get<bool>();
  s.fault = r->Get<bool>();
  s.plan.action = r->Get<int>();
  s.plan.duration = r->Get<double>();
  s.plan.segments = r->GetVector<Segment>();
  s.seg = r->Get<int>();
  s.seg_t = r->Get<double>();
  s.q_ref = r->Get<JointVector>();
  s.qd_ref = r->Get<JointVector>();
  s.payload = r->Get<Payload>();
  s.mounted_tool = r->Get<int>();
  s.crate_away = r->Get<std::array<bool, 2>>();
  s.counters = r->Get<TwinCounters>();
  return s;
}

}  // namespace

void PutTwinState(const TwinState& state, ByteWriter* w) {
  w->Put(kTwinStateTagFields);
  w->Put(kTwinFieldsVersion);
  FieldWriter fields(w, kTwinFieldsVersion);
  fields(state.logic);
  const std::string physics = state.physics.ToBytes();
  w->PutVector(std::vector<char>(physics.begin(), physics.end()));
}

TwinState GetTwinState(const mjModel* m, ByteReader* r) {
  TwinState state;
  const uint64_t tag = r->Get<uint64_t>();
  if (tag == kTwinStateTagFields) {
    const uint32_t version = r->Get<uint32_t>();
    if (version < 1 || version > kTwinFieldsVersion) r->Fail();
    FieldReader fields(r, version);
    fields(state.logic);
  } else if (tag == kTwinStateTagV1 && r->Get<uint64_t>() == sizeof(TwinLogicV1)) {
    state.logic = GetLogicV1(r);
  } else {
    r->Fail();
  }
  const std::vector<char> physics = r->GetVector<char>();
  state.physics.FromBytes(m, std::string(physics.begin(), physics.end()));
  if (state.logic.busy && (state.logic.seg < 0 ||
                           state.logic.seg >= static_cast<int>(state.logic.plan.segments.size()))) {
    r->Fail();
  }
  return state;
}

}  // namespace hrc
