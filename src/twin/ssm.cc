#include "hrc/twin/ssm.h"

#include <algorithm>
#include <cmath>

namespace hrc {

double PointAabbDistance(const double p[3], const Aabb& box) {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    double e = std::abs(p[i] - box.center[i]) - box.half[i];
    if (e > 0) s += e * e;
  }
  return std::sqrt(s);
}

namespace {

// the squared distance between the segment of `c` and `box`, and the segment parameter `t_best`
// of a closest point
double SegmentAabbSquared(const Capsule& c, const Aabb& box, double* t_best) {
  // the squared point-box distance along the segment p(t) = p0 + t d is convex and piecewise
  // quadratic in t; between breakpoints (where p(t) crosses a face plane) it is minimized exactly
  double d[3], breaks[8];
  int n = 0;
  breaks[n++] = 0;
  breaks[n++] = 1;
  for (int i = 0; i < 3; ++i) {
    d[i] = c.p1[i] - c.p0[i];
    if (d[i] == 0) continue;
    for (double face : {box.center[i] - box.half[i], box.center[i] + box.half[i]}) {
      double t = (face - c.p0[i]) / d[i];
      if (t > 0 && t < 1) breaks[n++] = t;
    }
  }
  for (int i = 1; i < n; ++i) {  // insertion sort: at most 8 values
    for (int j = i; j > 0 && breaks[j] < breaks[j - 1]; --j) std::swap(breaks[j], breaks[j - 1]);
  }
  double best = 1e300;
  for (int k = 0; k + 1 < n; ++k) {
    const double a = breaks[k], b = breaks[k + 1];
    const double mid = 0.5 * (a + b);
    // on this interval each axis is below, inside or above the box: a fixed quadratic
    double num = 0, den = 0, bound[3];
    bool active[3];
    for (int i = 0; i < 3; ++i) {
      double p = c.p0[i] + mid * d[i];
      double lo = box.center[i] - box.half[i], hi = box.center[i] + box.half[i];
      active[i] = p < lo || p > hi;
      bound[i] = p < lo ? lo : hi;
      if (active[i]) {
        num += (c.p0[i] - bound[i]) * d[i];
        den += d[i] * d[i];
      }
    }
    double t = den > 0 ? std::clamp(-num / den, a, b) : a;
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      if (!active[i]) continue;
      double e = c.p0[i] + t * d[i] - bound[i];
      s += e * e;
    }
    if (s < best) best = s, *t_best = t;
  }
  return best;
}

}  // namespace

double CapsuleAabbDistance(const Capsule& c, const Aabb& box) {
  double t;
  return std::max(0.0, std::sqrt(SegmentAabbSquared(c, box, &t)) - c.radius);
}

double CapsuleAabbClosest(const Capsule& c, const Aabb& box, double robot[3], double human[3]) {
  double t = 0;
  const double axis = std::sqrt(SegmentAabbSquared(c, box, &t));
  for (int i = 0; i < 3; ++i) {
    const double p = c.p0[i] + t * (c.p1[i] - c.p0[i]);
    human[i] = std::clamp(p, box.center[i] - box.half[i], box.center[i] + box.half[i]);
    // the capsule's surface point towards the box (the box point itself where they overlap)
    robot[i] = axis > c.radius ? p + (human[i] - p) * c.radius / axis : human[i];
  }
  return std::max(0.0, axis - c.radius);
}

Ssm::Ssm(const SsmConfig& c) : Ssm(c, RampStopping(c.t_stop)) {}

Ssm::Ssm(const SsmConfig& c, const StoppingModel& stopping) : config_(c), stopping_(stopping) {
  if (speed_dependent()) {
    protective_distance_ = ProtectiveDistance(c.v_robot, Payload::kNone);
    return;
  }
  double stopping_distance = c.v_robot * c.t_stop / 2;
  protective_distance_ = c.v_human * (c.t_reaction + c.t_stop) + c.v_robot * c.t_reaction +
                         stopping_distance + c.c_intrusion + c.z_human + c.z_robot;
}

double Ssm::StandstillDistance(Payload payload) const {
  const SsmConfig& c = config_;
  return c.v_human * (c.t_reaction + stopping_.time_s[PayloadIndex(payload)]) + c.c_intrusion +
         c.z_human + c.z_robot;
}

double Ssm::ProtectiveDistance(double speed, Payload payload) const {
  if (!speed_dependent()) return protective_distance_;
  return StandstillDistance(payload) +
         speed * (config_.t_reaction + stopping_.distance_per_speed_s[PayloadIndex(payload)]);
}

double Ssm::SlowDistance(const SsmMotion& motion) const {
  if (!speed_dependent()) return SlowDistance();
  return ProtectiveDistance(motion.unit_speed, motion.payload) + config_.slow_margin;
}

SsmZone Ssm::Zone(double d) const {
  if (d < protective_distance_) return SsmZone::kStop;
  if (d < SlowDistance()) return SsmZone::kSlow;
  return SsmZone::kFree;
}

double Ssm::TargetOverride(double d, const SsmMotion& motion) const {
  if (speed_dependent()) {
    // a protective stop below S_p at the measured speed; else the share of the full speed whose
    // S_p (plus its share of the margin) fits in d
    if (d < ProtectiveDistance(motion.speed, motion.payload)) return 0;
    if (motion.unit_speed <= 0) return 1;
    const double s0 = StandstillDistance(motion.payload);
    return std::clamp((d - s0) / (SlowDistance(motion) - s0), 0.0, 1.0);
  }
  switch (Zone(d)) {
    case SsmZone::kStop:
      return 0;
    case SsmZone::kFree:
      return 1;
    case SsmZone::kSlow:
      break;
  }
  if (config_.model == SsmModel::kZones) return config_.zone_slow_override;
  return (d - protective_distance_) / config_.slow_margin;
}

double Ssm::Proximity(double d, const SsmMotion& motion) const {
  if (speed_dependent()) {
    if (motion.unit_speed <= 0) return d < StandstillDistance(motion.payload) ? 1 : 0;
    const double s0 = StandstillDistance(motion.payload);
    return std::clamp((SlowDistance(motion) - d) / (SlowDistance(motion) - s0), 0.0, 1.0);
  }
  return std::clamp((SlowDistance() - d) / config_.slow_margin, 0.0, 1.0);
}

double Ssm::Ramp(double current, double target, double dt) const {
  if (target < current) return std::max(target, current - dt / config_.t_stop);
  return std::min(target, current + dt * config_.ramp_up);
}

}  // namespace hrc
