// Speed and Separation Monitoring (ISO/TS 15066 style) and the distance geometry it needs.
#ifndef HRC_TWIN_SSM_H_
#define HRC_TWIN_SSM_H_

#include <memory>

#include "hrc/base/config.h"
#include "hrc/twin/ssm_law.h"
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

// Returns `capsule`'s and `box`'s closest points and their distance (as CapsuleAabbDistance):
// `robot` on the capsule's surface, `human` on the box (equal points where they overlap).
double CapsuleAabbClosest(const Capsule& capsule, const Aabb& box, double robot[3],
                          double human[3]);

// The SSM zone the robot is in.
enum class SsmZone : int { kFree = 0, kSlow = 1, kStop = 2 };

// The Speed and Separation Monitoring of one parameter set: the law of its `ssm.model` (built
// from the registry, ssm_law.h) and the override ramp common to every model. A value: copies
// share the immutable law, so an Ssm may be copied into any number of twins and read from any
// thread; it holds no per-episode state (the override it ramps is the caller's).
//
// The nominal distances (ProtectiveDistance(), SlowDistance(), Zone, and the one-argument
// TargetOverride and Proximity) are those of the robot moving at ssm.v_robot towards the human
// without payload: the constant models' only ones, and what observations, rule policies and
// drawings read for the speed-dependent model.
class Ssm {
 public:
  // Builds the SSM of `config`; a model that reads a stopping model stops as the ramp does.
  explicit Ssm(const SsmConfig& config);
  // Builds the SSM of `config`; a model that reads a stopping model reads `stopping`.
  Ssm(const SsmConfig& config, const StoppingModel& stopping);

  // Returns whether S_p depends on the robot's motion (iso15066_speed), i.e. whether the twin
  // must measure the robot's speed towards the human for the model.
  bool speed_dependent() const { return law_->speed_dependent(); }

  // Returns the nominal S_p: the model's S_p at speed ssm.v_robot without payload (for the
  // constant models S_p = v_h (T_r + T_s) + v_r T_r + v_r T_s / 2 + C + Z_d + Z_r).
  double ProtectiveDistance() const { return protective_distance_; }

  // Returns S_p at robot speed `speed` (m/s towards the human) carrying `payload`; the constant
  // models return ProtectiveDistance().
  double ProtectiveDistance(double speed, Payload payload) const {
    return law_->ProtectiveDistance(speed, payload);
  }

  // Returns the nominal separation below which the robot starts to slow: S_p + slow_margin.
  double SlowDistance() const { return protective_distance_ + config_.slow_margin; }

  // Returns the separation below which the robot in `motion` is slowed: S_p at its speed at
  // override 1 plus slow_margin (the constant models: SlowDistance()).
  double SlowDistance(const SsmMotion& motion) const { return law_->SlowDistance(motion); }

  // Returns the separation at or beyond which the override is 1 and the proximity 0 for a robot
  // none of whose points moves faster than `max_unit_speed` m/s at override 1, carrying
  // `payload` (the free-zone certificate's bound; see SsmLaw::FreeDistance).
  double FreeDistance(double max_unit_speed, Payload payload) const {
    return law_->FreeDistance(max_unit_speed, payload);
  }

  // Returns the nominal zone for separation `d`: stop below S_p, slow below S_p + slow_margin,
  // free beyond.
  SsmZone Zone(double d) const;

  // Returns the override the SSM allows at separation `d`, in [0, 1], for the nominal motion:
  // 0 below S_p; 1 beyond S_p + slow_margin; in between linear (iso15066) or zone_slow_override
  // (zones).
  double TargetOverride(double d) const { return TargetOverride(d, NominalMotion()); }

  // Returns the override the SSM allows at separation `d` for the robot in `motion`; the
  // constant models ignore `motion`.
  double TargetOverride(double d, const SsmMotion& motion) const {
    return law_->TargetOverride(d, motion);
  }

  // Returns the proximity depth at `d`, in [0, 1]: 0 beyond the slowing distance, 1 at S_p or
  // closer, linear in between (used by the proximity penalty). For iso15066_speed 1 minus the
  // override the robot in `motion` is allowed (0 for a robot not approaching outside S_p(0)).
  double Proximity(double d) const { return Proximity(d, NominalMotion()); }
  // Returns the proximity depth at `d` for the robot in `motion` (as Proximity(d)).
  double Proximity(double d, const SsmMotion& motion) const { return law_->Proximity(d, motion); }

  // Returns the next override after `dt` seconds, moving `current` towards `target` no faster
  // than 1/t_stop per second down (a full stop takes T_s) and ramp_up per second up.
  double Ramp(double current, double target, double dt) const;

  // Returns the parameters the SSM was built with.
  const SsmConfig& config() const { return config_; }
  // Returns the stopping model the SSM was built with (read only by a speed-dependent model).
  const StoppingModel& stopping() const { return stopping_; }
  // Returns the model's law.
  const SsmLaw& law() const { return *law_; }

 private:
  // the motion the nominal distances assume: ssm.v_robot towards the human, no payload
  SsmMotion NominalMotion() const { return {config_.v_robot, config_.v_robot, Payload::kNone}; }

  SsmConfig config_;
  StoppingModel stopping_;
  std::shared_ptr<const SsmLaw> law_;  // immutable, shared by copies
  double protective_distance_;
};

}  // namespace hrc

#endif  // HRC_TWIN_SSM_H_
