// ssm.model iso15066 (the default): a constant protective separation distance for the configured
// robot speed, and an override linear in the slowing zone.
#ifndef HRC_TWIN_SSM_ISO15066_H_
#define HRC_TWIN_SSM_ISO15066_H_

#include <memory>

#include "hrc/twin/ssm_law.h"

namespace hrc {

// The constant ISO/TS 15066 law: S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r with
// v_r = ssm.v_robot and the stopping distance S_s = v_r T_s / 2 of constant deceleration over
// T_s = ssm.t_stop, whatever the robot does. The target override is 0 below S_p, 1 at or beyond
// S_p + ssm.slow_margin, and (d - S_p) / slow_margin in between. The motion is ignored.
class Iso15066Law : public SsmLaw {
 public:
  // Builds the law of `config`.
  explicit Iso15066Law(const SsmConfig& config);

  bool speed_dependent() const override { return false; }
  // Returns the constant S_p whatever `speed` and `payload`.
  double ProtectiveDistance(double speed, Payload payload) const override;
  // Returns S_p + slow_margin whatever `motion`.
  double SlowDistance(const SsmMotion& motion) const override;
  // Returns S_p + slow_margin whatever the speed and payload.
  double FreeDistance(double max_unit_speed, Payload payload) const override;
  double TargetOverride(double d, const SsmMotion& motion) const override;
  // Returns (S_p + slow_margin - d) / slow_margin clamped to [0, 1].
  double Proximity(double d, const SsmMotion& motion) const override;

 protected:
  // Returns the constant S_p.
  double protective_distance() const { return protective_distance_; }
  // Returns the slowing distance S_p + slow_margin.
  double slow_distance() const { return protective_distance_ + config_.slow_margin; }
  const SsmConfig& config() const { return config_; }

 private:
  SsmConfig config_;
  double protective_distance_;
};

// Returns the Iso15066Law of `config` (the registry's factory; `stopping` is not read).
std::unique_ptr<SsmLaw> MakeIso15066Law(const SsmConfig& config, const StoppingModel& stopping);

}  // namespace hrc

#endif  // HRC_TWIN_SSM_ISO15066_H_
