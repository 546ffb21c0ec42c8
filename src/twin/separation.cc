// Separation and approach kinematics: the bounding capsules of the robot's geoms, the separation
// between them and the human box, and the robot's speed towards the human at the closest point
// (the speed-dependent SSM).
#include "hrc/twin/separation.h"

#include <algorithm>
#include <cmath>

#include "hrc/twin/twin.h"

namespace hrc {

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

Aabb Twin::HumanBox() const {
  const Point2& p = s_.human.position;
  const Point3& half = cell_->layout().human_half;
  return Aabb{{p[0], p[1], half[2]}, {half[0], half[1], half[2]}};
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
  if (s_.mounted_tool >= 0) consider(cell_->geom_tool[s_.mounted_tool]);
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

}  // namespace hrc
