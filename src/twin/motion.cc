#include "hrc/twin/motion.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "hrc/base/rng.h"

namespace hrc {
namespace {

constexpr double kIkTolerance = 1e-3;

}  // namespace

void Segment::Profile(double t, double* s, double* sdot) const {
  if (t >= duration || duration <= 0) {
    *s = 1;
    *sdot = 0;
    return;
  }
  if (t <= 0) {
    *s = 0;
    *sdot = 0;
    return;
  }
  if (t_accel <= 0) {  // dwell
    *s = t / duration;
    *sdot = 0;
    return;
  }
  const double a = s_accel, ta = t_accel;
  if (t < ta) {
    *s = 0.5 * a * t * t;
    *sdot = a * t;
  } else if (t < duration - ta) {
    *s = 0.5 * a * ta * ta + a * ta * (t - ta);
    *sdot = a * ta;
  } else {
    double r = duration - t;
    *s = 1 - 0.5 * a * r * r;
    *sdot = a * r;
  }
}

Planner::Planner(std::shared_ptr<const CellModel> cell, const RobotConfig& config)
    : cell_(std::move(cell)), config_(config) {
  // home: tool down, tucked above the carriage. IK from several seeds; keep the home whose
  // place poses are all reachable and nearest to it in joint space (compact motions).
  const CellLayout& layout = cell_->layout();
  const Point3& home_target = layout.robot_home;
  auto rail_for = [&](double x) { return std::clamp(x, layout.rail_min, layout.rail_max); };
  Rng rng(7);
  double best_score = 1e18;
  std::string unreachable = "the robot's home pose";
  for (int attempt = 0; attempt < 24; ++attempt) {
    JointVector seed{};
    for (int i = 1; i < kRobotDof; ++i) seed[i] = (2 * rng.Uniform() - 1) * 3.14159;
    JointVector home;
    if (cell_->SolveIk(home_target.data(), 0, seed, &home) > kIkTolerance) continue;
    const int n = static_cast<int>(layout.place.size());
    std::vector<JointVector> above(n), at(n);
    double score = 0;
    bool ok = true;
    for (int p = 0; p < n && ok; ++p) {
      const Point3& point = layout.place[p];
      Point3 up = point;
      up[2] += config_.approach_height;
      double rail = rail_for(point[0]);
      JointVector start = home;
      start[0] = rail;
      // from home, else from home with the base turned
      double e1 = 1e9, e2 = 1e9;
      for (double turn : {0.0, 1.5708, -1.5708, 3.14159}) {
        JointVector seed_q = start;
        seed_q[1] += turn;
        e1 = cell_->SolveIk(up.data(), rail, seed_q, &above[p]);
        e2 = cell_->SolveIk(point.data(), rail, above[p], &at[p]);
        if (e1 <= kIkTolerance && e2 <= kIkTolerance) break;
      }
      if (e1 > kIkTolerance || e2 > kIkTolerance) {
        ok = false;
        unreachable = cell_->cell().stations()[p].label;
        break;
      }
      for (int i = 1; i < kRobotDof; ++i) {
        score += std::abs(above[p][i] - start[i]) + std::abs(at[p][i] - above[p][i]);
      }
    }
    if (ok && score < best_score) {
      best_score = score;
      home_arm_ = home;
      above_ = above;
      at_ = at;
    }
  }
  if (best_score >= 1e18) {
    throw ModelError(cell_->source() + ": the robot cannot reach " + unreachable);
  }
}

JointVector Planner::Home(double rail_x) const {
  JointVector q = home_arm_;
  q[0] = rail_x;
  return q;
}

Segment Planner::Move(const JointVector& q0, const JointVector& q1, Primitive primitive) const {
  Segment seg;
  seg.q0 = q0;
  seg.q1 = q1;
  seg.primitive = primitive;
  // the normalized profile's limits are the tightest over joints
  double vs = 1e30, as = 1e30;
  for (int i = 0; i < kRobotDof; ++i) {
    double delta = std::abs(q1[i] - q0[i]);
    if (delta < 1e-9) continue;
    double v = i == 0 ? config_.rail_vmax : config_.joint_vmax;
    double a = i == 0 ? config_.rail_amax : config_.joint_amax;
    vs = std::min(vs, v / delta);
    as = std::min(as, a / delta);
  }
  if (vs >= 1e30) return seg;  // no motion
  if (1.0 > vs * vs / as) {
    seg.t_accel = vs / as;
    seg.duration = 1.0 / vs + seg.t_accel;
  } else {
    seg.t_accel = std::sqrt(1.0 / as);
    seg.duration = 2 * seg.t_accel;
  }
  seg.s_accel = as;
  return seg;
}

MotionPlan Planner::Plan(int action, int variant, double rail_x) const {
  MotionPlan plan;
  plan.action = action;
  JointVector q = Home(rail_x);
  auto add = [&](const JointVector& target, Primitive primitive, int place) {
    Segment seg = Move(q, target, primitive);
    seg.place = place;
    q = target;
    if (seg.duration > 0) plan.segments.push_back(seg);
  };
  auto seconds = [&](Dwell d) {
    switch (d) {
      case Dwell::kGrasp:
        return config_.grasp_s;
      case Dwell::kRelease:
        return config_.release_s;
      case Dwell::kToolLock:
        return config_.tool_lock_s;
    }
    return 0.0;
  };
  const ActionDef& def = cell_->cell().action(action);
  if (def.variants.empty()) return plan;
  // each visit: go above its station, descend, dwell (its effects happen at the end), retreat
  const VariantDef& v = def.variants[variant];
  for (size_t i = 0; i < v.visits.size(); ++i) {
    const int place = v.visits[i].station;
    add(above_[place], Primitive::kTransfer, place);
    add(at_[place], Primitive::kDescend, place);
    Segment seg;
    seg.q0 = seg.q1 = q;
    seg.duration = seconds(v.visits[i].dwell);
    seg.primitive = v.visits[i].primitive;
    seg.variant = variant;
    seg.visit = static_cast<int>(i);
    seg.place = place;
    plan.segments.push_back(seg);
    add(above_[place], Primitive::kRetreat, place);
  }
  add(Home(q[0]), Primitive::kReturn, -1);
  for (const Segment& s : plan.segments) plan.duration += s.duration;
  return plan;
}

}  // namespace hrc
