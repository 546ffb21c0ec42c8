// The SSM: the capsule-box distance geometry it measures by, and the Ssm value that ramps the
// override its model's law (ssm_law.h) allows.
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

Ssm::Ssm(const SsmConfig& c, const StoppingModel& stopping)
    : config_(c),
      stopping_(stopping),
      law_(MakeSsmLaw(c, stopping)),
      protective_distance_(law_->ProtectiveDistance(c.v_robot, Payload::kNone)) {}

SsmZone Ssm::Zone(double d) const {
  if (d < protective_distance_) return SsmZone::kStop;
  if (d < SlowDistance()) return SsmZone::kSlow;
  return SsmZone::kFree;
}

double Ssm::Ramp(double current, double target, double dt) const {
  if (target < current) return std::max(target, current - dt / config_.t_stop);
  return std::min(target, current + dt * config_.ramp_up);
}

}  // namespace hrc
