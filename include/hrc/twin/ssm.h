// Speed and Separation Monitoring (ISO/TS 15066 style) and the distance geometry it needs.
#ifndef HRC_TWIN_SSM_H_
#define HRC_TWIN_SSM_H_

#include "hrc/base/config.h"

namespace hrc {

// An axis-aligned box, e.g. the human volume.
struct Aabb {
  double center[3];
  double half[3];
};

// A capsule: the segment p0-p1 swept by a sphere of `radius` (a sphere when p0 == p1).
struct Capsule {
  double p0[3];
  double p1[3];
  double radius;
};

// Returns the distance from point `p` to box `box` (0 inside).
double PointAabbDistance(const double p[3], const Aabb& box);

// Returns the distance between the surfaces of `capsule` and `box` (0 if they overlap).
double CapsuleAabbDistance(const Capsule& capsule, const Aabb& box);

// The SSM zone the robot is in.
enum class SsmZone : int { kFree = 0, kSlow = 1, kStop = 2 };

// The ISO/TS 15066 protective separation distance and the speed override it implies.
class Ssm {
 public:
  explicit Ssm(const SsmConfig& config);

  // Returns S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r, with the robot's stopping
  // distance S_s = v_r T_s / 2 (constant deceleration).
  double ProtectiveDistance() const { return protective_distance_; }

  // Returns the separation below which the robot starts to slow: S_p + slow_margin.
  double SlowDistance() const { return protective_distance_ + config_.slow_margin; }

  // Returns the zone for separation `d`.
  SsmZone Zone(double d) const;

  // Returns the override the SSM allows at separation `d`, in [0, 1]: 0 below S_p; 1 beyond
  // S_p + slow_margin; in between linear (iso15066) or zone_slow_override (zones).
  double TargetOverride(double d) const;

  // Returns the proximity depth at `d`, in [0, 1]: 0 beyond the slowing distance, 1 at S_p or
  // closer, linear in between (used by the proximity penalty).
  double Proximity(double d) const;

  // Returns the next override after `dt` seconds, moving `current` towards `target` no faster
  // than 1/t_stop per second down (a full stop takes T_s) and ramp_up per second up.
  double Ramp(double current, double target, double dt) const;

  const SsmConfig& config() const { return config_; }

 private:
  SsmConfig config_;
  double protective_distance_;
};

}  // namespace hrc

#endif  // HRC_TWIN_SSM_H_
