#include "hrc/ssm.h"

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

double CapsuleAabbDistance(const Capsule& c, const Aabb& box) {
  // the point-box distance along the segment is convex: golden-section search on t in [0, 1]
  auto at = [&](double t) {
    double p[3];
    for (int i = 0; i < 3; ++i) p[i] = c.p0[i] + t * (c.p1[i] - c.p0[i]);
    return PointAabbDistance(p, box);
  };
  double lo = 0, hi = 1;
  const double g = 0.6180339887498949;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = at(x1), f2 = at(x2);
  for (int k = 0; k < 40 && hi - lo > 1e-6; ++k) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = at(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = at(x2);
    }
  }
  double best = std::min({f1, f2, at(0), at(1)});
  return std::max(0.0, best - c.radius);
}

Ssm::Ssm(const SsmConfig& c) : config_(c) {
  double stopping = c.v_robot * c.t_stop / 2;
  protective_distance_ = c.v_human * (c.t_reaction + c.t_stop) + c.v_robot * c.t_reaction +
                         stopping + c.c_intrusion + c.z_human + c.z_robot;
}

SsmZone Ssm::Zone(double d) const {
  if (d < protective_distance_) return SsmZone::kStop;
  if (d < SlowDistance()) return SsmZone::kSlow;
  return SsmZone::kFree;
}

double Ssm::TargetOverride(double d) const {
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

double Ssm::Proximity(double d) const {
  return std::clamp((SlowDistance() - d) / config_.slow_margin, 0.0, 1.0);
}

double Ssm::Ramp(double current, double target, double dt) const {
  if (target < current) return std::max(target, current - dt / config_.t_stop);
  return std::min(target, current + dt * config_.ramp_up);
}

}  // namespace hrc
