// ssm.model iso15066_speed: the protective separation distance of ISO/TS 15066 clause 5.5.4 from
// the robot's measured speed towards the human and the carried payload's stopping model
// (docs/ssm.md).
#ifndef HRC_TWIN_SSM_ISO15066_SPEED_H_
#define HRC_TWIN_SSM_ISO15066_SPEED_H_

#include <memory>

#include "hrc/twin/ssm_law.h"

namespace hrc {

// The speed-dependent law:
//   S_p(v) = v_h (T_r + T_s) + v T_r + S_s(v) + C + Z_d + Z_r,  S_s(v) = v (S_s / v)
// with T_s and S_s / v those the stopping model gives the payload carried (a commissioned
// stopping table, or the ramp's own stop). It slows the robot so that the separation d it keeps
// stays consistent with its own speed: override = (d - S_p(0)) / (S_p(v_1) - S_p(0) +
// slow_margin) for v_1 the speed at override 1, so at override o the robot's S_p(o v_1) is at
// most d - o slow_margin; and it stops whenever d < S_p(v) at its measured speed v.
class Iso15066SpeedLaw : public SsmLaw {
 public:
  // Builds the law of `config` with the stopping model `stopping`.
  Iso15066SpeedLaw(const SsmConfig& config, const StoppingModel& stopping);

  bool speed_dependent() const override { return true; }
  // Returns S_p(speed) with the payload's stopping time and distance per m/s.
  double ProtectiveDistance(double speed, Payload payload) const override;
  // Returns S_p(motion.unit_speed) + slow_margin with the motion's payload.
  double SlowDistance(const SsmMotion& motion) const override;
  // Returns the larger of the slowing distance at `max_unit_speed` and the nominal one (S_p at
  // ssm.v_robot without payload, plus slow_margin).
  double FreeDistance(double max_unit_speed, Payload payload) const override;
  // Returns 0 below S_p at the measured speed, 1 for a robot not approaching at override 1, else
  // (d - S_p(0)) / (SlowDistance(motion) - S_p(0)) clamped to [0, 1].
  double TargetOverride(double d, const SsmMotion& motion) const override;
  // Returns 1 minus the override allowed outside the stop: for a robot not approaching at
  // override 1, 1 inside S_p(0) and 0 outside.
  double Proximity(double d, const SsmMotion& motion) const override;

 private:
  // S_p(0) with `payload`
  double StandstillDistance(Payload payload) const;

  SsmConfig config_;
  StoppingModel stopping_;
};

// Returns the Iso15066SpeedLaw of `config` and `stopping` (the registry's factory).
std::unique_ptr<SsmLaw> MakeIso15066SpeedLaw(const SsmConfig& config,
                                             const StoppingModel& stopping);

}  // namespace hrc

#endif  // HRC_TWIN_SSM_ISO15066_SPEED_H_
