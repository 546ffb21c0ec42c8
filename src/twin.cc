#include "hrc/twin.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hrc {
namespace {

constexpr double kParkZ = -5.0;  // below the floor: out of view

void SetAlpha(mjModel* m, int geom, bool visible) { m->geom_rgba[4 * geom + 3] = visible ? 1 : 0; }

// the bounding capsule of a geom at its current pose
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

}  // namespace

Twin::Twin(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
           const Config& config)
    : cell_(std::move(cell)),
      planner_(std::move(planner)),
      config_(config),
      process_(config.process),
      ssm_(config.ssm),
      human_(config.human, process_) {
  model_ = mj_copyModel(nullptr, cell_->model());
  data_ = mj_makeData(model_);
  substeps_ =
      std::max(1, static_cast<int>(std::lround(config_.env.control_dt / model_->opt.timestep)));
  for (int i = 0; i < kRobotDof; ++i) {
    const mjtNum* bias = model_->actuator_biasprm + mjNBIAS * cell_->actuator[i];
    servo_lead_[i] = bias[1] != 0 ? bias[2] / bias[1] : 0;  // kv / kp
  }
}

Twin::~Twin() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void Twin::Reset(uint64_t seed) {
  rng_.Seed(seed);
  mj_resetData(model_, data_);
  state_ = process_.Initial();
  human_.Reset(state_, &rng_);
  time_ = 0;
  override_ = 1;
  busy_ = false;
  fault_ = false;
  plan_ = MotionPlan{};
  payload_ = Payload::kNone;
  mounted_tool_ = state_.tool;
  crate_away_[0] = crate_away_[1] = false;
  counters_ = TwinCounters{};
  q_ref_ = planner_->Home(0);
  qd_ref_ = {};
  for (int i = 0; i < kRobotDof; ++i) {
    data_->qpos[cell_->qpos_adr[i]] = q_ref_[i];
    data_->ctrl[cell_->actuator[i]] = q_ref_[i];
  }
  mj_forward(model_, data_);
  separation_ = ComputeSeparation();
  counters_.min_separation = separation_;
  SyncScene();
}

MotionPlan Twin::PlanFor(int action) const {
  return planner_->Plan(action, state_, q_ref_[0], process_.CrateToShip(state_));
}

double Twin::PlannedDuration(int action) const { return PlanFor(action).duration; }

void Twin::StartAction(int action) {
  if (action == kWait) return;
  plan_ = PlanFor(action);
  if (plan_.segments.empty()) return;
  seg_ = 0;
  seg_t_ = 0;
  busy_ = true;
}

void Twin::ApplyEvent(const Segment& seg) {
  switch (seg.event) {
    case SegmentEvent::kPickPiece:
      process_.PickPiece(&state_, seg.arg);
      payload_ = Payload::kPiece;
      payload_type_ = seg.arg;
      break;
    case SegmentEvent::kPlacePiece:
      process_.PlacePiece(&state_, seg.arg, seg.arg2);
      payload_ = Payload::kNone;
      break;
    case SegmentEvent::kPickBox:
      payload_type_ = std::max(0, state_.slot[seg.arg].type);
      process_.PickBox(&state_, seg.arg);
      payload_ = Payload::kBox;
      break;
    case SegmentEvent::kPlaceBox:
      process_.PlaceBoxInCrate(&state_, seg.arg);
      payload_ = Payload::kNone;
      break;
    case SegmentEvent::kPickCrate:
    case SegmentEvent::kPickEmptyCrate:
      crate_away_[seg.arg] = true;
      payload_ = Payload::kCrate;
      payload_type_ = seg.arg;
      break;
    case SegmentEvent::kShipCrate:
      process_.ShipCrate(&state_, seg.arg);
      payload_ = Payload::kNone;
      break;
    case SegmentEvent::kPlaceCrate:
      crate_away_[seg.arg] = false;
      payload_ = Payload::kNone;
      break;
    case SegmentEvent::kDetachTool:
      mounted_tool_ = -1;
      break;
    case SegmentEvent::kAttachTool:
      mounted_tool_ = seg.arg;
      state_.tool = seg.arg;
      break;
    case SegmentEvent::kNone:
      return;
  }
  SyncScene();
}

void Twin::Advance(double dtau) {
  seg_t_ += dtau;
  while (busy_ && seg_t_ >= plan_.segments[seg_].duration) {
    seg_t_ -= plan_.segments[seg_].duration;
    ApplyEvent(plan_.segments[seg_]);
    if (++seg_ == static_cast<int>(plan_.segments.size())) {
      busy_ = false;
      q_ref_ = plan_.segments.back().q1;
      qd_ref_ = {};
      return;
    }
  }
  const Segment& seg = plan_.segments[seg_];
  double s, sdot;
  seg.Profile(seg_t_, &s, &sdot);
  for (int i = 0; i < kRobotDof; ++i) {
    double delta = seg.q1[i] - seg.q0[i];
    q_ref_[i] = seg.q0[i] + s * delta;
    qd_ref_[i] = sdot * override_ * delta;
  }
}

void Twin::SetPose() {
  for (int i = 0; i < kRobotDof; ++i) data_->qpos[cell_->qpos_adr[i]] = q_ref_[i];
  mj_kinematics(model_, data_);
}

void Twin::StepPhysics(double dt) {
  const double h = dt / substeps_;
  for (int k = 0; k < substeps_; ++k) {
    if (busy_) Advance(h * override_);
    // position servos with velocity lead; gravity and Coriolis from the previous step
    for (int i = 0; i < kRobotDof; ++i) {
      data_->ctrl[cell_->actuator[i]] = q_ref_[i] + servo_lead_[i] * qd_ref_[i];
    }
    for (int i = 0; i < model_->nv; ++i) data_->qfrc_applied[i] = data_->qfrc_bias[i];
    mj_step(model_, data_);
    ++counters_.physics_steps;
  }
  if (data_->warning[mjWARN_BADQACC].number > 0 || data_->warning[mjWARN_BADQPOS].number > 0 ||
      !std::isfinite(data_->qpos[cell_->qpos_adr[1]])) {
    fault_ = true;
  }
}

void Twin::Tick() {
  const double dt = config_.env.control_dt;
  time_ += dt;
  ++counters_.ticks;
  if (human_.Step(dt, &state_, &rng_)) SyncScene();

  // SSM: separation at the current pose sets the override, with ramp limits
  separation_ = ComputeSeparation();
  const double before = override_;
  override_ = ssm_.Ramp(override_, ssm_.TargetOverride(separation_), dt);
  counters_.min_separation = std::min(counters_.min_separation, separation_);
  if (busy_) {
    if (override_ <= 0 && before > 0) ++counters_.halts;
    if (override_ <= 0) {
      counters_.halted_s += dt;
    } else if (override_ < 1) {
      counters_.slowed_s += dt;
    }
    counters_.proximity_s += ssm_.Proximity(separation_) * dt;
  }

  // robot: exact tracking (kinematic) or servos under mj_step (dynamic)
  if (config_.env.physics == Physics::kDynamic) {
    StepPhysics(dt);
  } else if (busy_ && override_ > 0) {
    const JointVector before_q = q_ref_;
    Advance(dt * override_);
    if (q_ref_ != before_q) SetPose();  // dwells do not move the robot
  }
}

Aabb Twin::HumanBox() const {
  const auto& p = human_.position();
  return Aabb{{p[0], p[1], Human::kHalf[2]}, {Human::kHalf[0], Human::kHalf[1], Human::kHalf[2]}};
}

double Twin::ComputeSeparation() const {
  const Aabb box = HumanBox();
  double best = 1e9;
  auto consider = [&](int g) {
    Capsule c = GeomCapsule(model_, data_, g);
    // cheap lower bound from the capsule's bounding sphere
    double mid[3], half2 = 0;
    for (int i = 0; i < 3; ++i) {
      mid[i] = 0.5 * (c.p0[i] + c.p1[i]);
      half2 += 0.25 * (c.p1[i] - c.p0[i]) * (c.p1[i] - c.p0[i]);
    }
    if (PointAabbDistance(mid, box) - std::sqrt(half2) - c.radius >= best) return;
    best = std::min(best, CapsuleAabbDistance(c, box));
  };
  for (int g : cell_->robot_geoms) consider(g);
  if (mounted_tool_ >= 0) consider(cell_->geom_tool[mounted_tool_]);
  if (payload_ != Payload::kNone) consider(cell_->geom_payload[static_cast<int>(payload_) - 1]);
  return best;
}

void Twin::TcpPosition(double tcp[3]) const {
  mju_copy3(tcp, data_->site_xpos + 3 * cell_->tcp_site);
}

void Twin::SyncScene() {
  const CellModel& c = *cell_;
  auto place = [&](int mocap, double x, double y, double z) {
    data_->mocap_pos[3 * mocap] = x;
    data_->mocap_pos[3 * mocap + 1] = y;
    data_->mocap_pos[3 * mocap + 2] = z;
  };
  const auto& h = human_.position();
  place(c.mocap_human, h[0], h[1], Human::kHalf[2]);
  for (int i = 0; i < 2; ++i) {
    const BoxSlot& b = state_.slot[i];
    place(c.mocap_box[i], i == 0 ? -0.35 : 0.35, 0, b.present ? 0.805 : kParkZ);
    for (int k = 0; k < 6; ++k) {
      int g = c.geom_box_pieces[i][k];
      SetAlpha(model_, g, b.present && k < b.fill);
      const float* col = model_->geom_rgba + 4 * c.geom_feeder_pieces[b.type == kTypeB ? 1 : 0][0];
      for (int j = 0; j < 3; ++j) model_->geom_rgba[4 * g + j] = col[j];
    }
    SetAlpha(model_, c.geom_lid[i], b.present && b.closed);
    for (int k = 0; k < 12; ++k) SetAlpha(model_, c.geom_feeder_pieces[i][k], k < state_.feeder[i]);
    place(c.mocap_crate[i], i == 0 ? -1.7 : 1.7, 0, crate_away_[i] ? kParkZ : 0.81);
    for (int k = 0; k < 4; ++k) SetAlpha(model_, c.geom_crate_boxes[i][k], k < state_.crate[i]);
    for (int k = 0; k < 4; ++k) SetAlpha(model_, c.geom_shipped[i][k], k < state_.shipped[i]);
    // tools: on the flange when mounted, else on the rack
    SetAlpha(model_, c.geom_tool[i], mounted_tool_ == i);
    auto rack = PlacePoint(kPlaceRackComponent + i);
    place(c.mocap_rack_tool[i], rack[0], rack[1], mounted_tool_ == i ? kParkZ : rack[2] + 0.075);
  }
  SetAlpha(model_, c.geom_payload[0], payload_ == Payload::kPiece);
  SetAlpha(model_, c.geom_payload[1], payload_ == Payload::kBox);
  SetAlpha(model_, c.geom_payload[2], payload_ == Payload::kCrate);
}

}  // namespace hrc
