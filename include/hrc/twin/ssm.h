// Speed and Separation Monitoring (ISO/TS 15066 style) and the distance geometry it needs.
#ifndef HRC_TWIN_SSM_H_
#define HRC_TWIN_SSM_H_

#include "hrc/base/config.h"
#include "hrc/twin/stopping.h"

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

// The robot's motion towards the human, as the speed-dependent model reads it (ISO/TS 15066
// uses the speed of the robot in the direction of the operator; moving away counts as zero).
struct SsmMotion {
  double unit_speed = 0;  // m/s of the closest point towards the human at speed override 1
  double speed = 0;       // m/s of the closest point towards the human now (measured)
  Payload payload = Payload::kNone;
};

// Returns `capsule`'s and `box`'s closest points and their distance (as CapsuleAabbDistance):
// `robot` on the capsule's surface, `human` on the box (equal points where they overlap).
double CapsuleAabbClosest(const Capsule& capsule, const Aabb& box, double robot[3],
                          double human[3]);

// The ISO/TS 15066 protective separation distance and the speed override it implies.
//
// ssm.model iso15066 and zones use a constant S_p, computed for the configured robot speed
// ssm.v_robot and the ramp's stopping time ssm.t_stop. iso15066_speed computes it from the
// robot's current speed towards the human and the stopping model (a commissioned stopping table,
// or the ramp's own stop):
//   S_p(v) = v_h (T_r + T_s) + v T_r + S_s(v) + C + Z_d + Z_r,  S_s(v) = v (S_s / v)
// with T_s and S_s / v those of the payload carried. It slows the robot so that the separation
// d it keeps stays consistent with its own speed: override = (d - S_p(0)) / (S_p(v_1) - S_p(0)
// + slow_margin) for v_1 the speed at override 1, so at override o the robot's S_p(o v_1) is at
// most d - o slow_margin; and it stops whenever d < S_p(v) at its measured speed v.
class Ssm {
 public:
  // Builds the SSM of `config`; the speed-dependent model stops as the ramp does.
  explicit Ssm(const SsmConfig& config);
  // Builds the SSM of `config`; the speed-dependent model reads `stopping`.
  Ssm(const SsmConfig& config, const StoppingModel& stopping);

  // Returns whether S_p depends on the robot's motion (iso15066_speed).
  bool speed_dependent() const { return config_.model == SsmModel::kIso15066Speed; }

  // Returns the constant models' S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r, with the
  // robot's stopping distance S_s = v_r T_s / 2 (constant deceleration). For iso15066_speed the
  // nominal value: its S_p at speed ssm.v_robot without payload (observations, rule policies and
  // drawings use it).
  double ProtectiveDistance() const { return protective_distance_; }

  // Returns S_p at robot speed `speed` (m/s towards the human) carrying `payload`; the constant
  // models return ProtectiveDistance().
  double ProtectiveDistance(double speed, Payload payload) const;

  // Returns the separation below which the robot starts to slow: S_p + slow_margin (nominal for
  // iso15066_speed).
  double SlowDistance() const { return protective_distance_ + config_.slow_margin; }

  // Returns the separation below which the robot in `motion` is slowed: S_p at its speed at
  // override 1 plus slow_margin (the constant models: SlowDistance()).
  double SlowDistance(const SsmMotion& motion) const;

  // Returns the zone for separation `d` (nominal for iso15066_speed).
  SsmZone Zone(double d) const;

  // Returns the override the SSM allows at separation `d`, in [0, 1]: 0 below S_p; 1 beyond
  // S_p + slow_margin; in between linear (iso15066) or zone_slow_override (zones). The nominal
  // motion for iso15066_speed.
  double TargetOverride(double d) const { return TargetOverride(d, NominalMotion()); }

  // Returns the override the SSM allows at separation `d` for the robot in `motion` (see the
  // class comment); the constant models ignore `motion`.
  double TargetOverride(double d, const SsmMotion& motion) const;

  // Returns the proximity depth at `d`, in [0, 1]: 0 beyond the slowing distance, 1 at S_p or
  // closer, linear in between (used by the proximity penalty). For iso15066_speed 1 minus the
  // override the robot in `motion` is allowed (0 for a robot not approaching outside S_p(0)).
  double Proximity(double d) const { return Proximity(d, NominalMotion()); }
  double Proximity(double d, const SsmMotion& motion) const;

  // Returns the next override after `dt` seconds, moving `current` towards `target` no faster
  // than 1/t_stop per second down (a full stop takes T_s) and ramp_up per second up.
  double Ramp(double current, double target, double dt) const;

  const SsmConfig& config() const { return config_; }
  const StoppingModel& stopping() const { return stopping_; }

 private:
  // the motion the nominal distances assume: ssm.v_robot towards the human, no payload
  SsmMotion NominalMotion() const { return {config_.v_robot, config_.v_robot, Payload::kNone}; }
  // S_p(0) of the speed-dependent model with `payload`
  double StandstillDistance(Payload payload) const;

  SsmConfig config_;
  StoppingModel stopping_;
  double protective_distance_;
};

}  // namespace hrc

#endif  // HRC_TWIN_SSM_H_
