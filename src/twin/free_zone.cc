// The free-zone certificate (docs/speed.md, tick skipping): the last exact separation with the pose
// and human position it was computed at, and the per-joint reach that bounds how far the robot's
// geometry can have moved since. While the bound keeps the robot in the free zone a tick skips the
// separation; its pose and separation are settled when something reads them.
#include <algorithm>
#include <cmath>
#include <vector>

#include "hrc/twin/twin.h"

namespace hrc {

void Twin::ComputeReach() {
  const mjModel* m = cell_->model();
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
  // at override 1 no point of the robot moves faster than the joints' reach allows (measured only
  // for a model that reads the motion)
  double speed = 0;
  if (ssm_.speed_dependent()) {
    const JointVector qd = UnitVelocity();
    for (int i = 0; i < kRobotDof; ++i) speed += reach_[i] * std::abs(qd[i]);
  }
  return bound >= ssm_.FreeDistance(speed, s_.payload) && bound >= s_.counters.min_separation;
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

}  // namespace hrc
