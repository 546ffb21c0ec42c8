#include "hrc/twin/ssm_iso15066_speed.h"

#include <algorithm>

namespace hrc {

Iso15066SpeedLaw::Iso15066SpeedLaw(const SsmConfig& config, const StoppingModel& stopping)
    : config_(config), stopping_(stopping) {}

double Iso15066SpeedLaw::StandstillDistance(Payload payload) const {
  const SsmConfig& c = config_;
  return c.v_human * (c.t_reaction + stopping_.time_s[PayloadIndex(payload)]) + c.c_intrusion +
         c.z_human + c.z_robot;
}

double Iso15066SpeedLaw::ProtectiveDistance(double speed, Payload payload) const {
  return StandstillDistance(payload) +
         speed * (config_.t_reaction + stopping_.distance_per_speed_s[PayloadIndex(payload)]);
}

double Iso15066SpeedLaw::SlowDistance(const SsmMotion& motion) const {
  return ProtectiveDistance(motion.unit_speed, motion.payload) + config_.slow_margin;
}

double Iso15066SpeedLaw::FreeDistance(double max_unit_speed, Payload payload) const {
  const double nominal = ProtectiveDistance(config_.v_robot, Payload::kNone) + config_.slow_margin;
  return std::max(nominal, SlowDistance({max_unit_speed, max_unit_speed, payload}));
}

double Iso15066SpeedLaw::TargetOverride(double d, const SsmMotion& motion) const {
  // a protective stop below S_p at the measured speed; else the share of the full speed whose
  // S_p (plus its share of the margin) fits in d
  if (d < ProtectiveDistance(motion.speed, motion.payload)) return 0;
  if (motion.unit_speed <= 0) return 1;
  const double s0 = StandstillDistance(motion.payload);
  return std::clamp((d - s0) / (SlowDistance(motion) - s0), 0.0, 1.0);
}

double Iso15066SpeedLaw::Proximity(double d, const SsmMotion& motion) const {
  if (motion.unit_speed <= 0) return d < StandstillDistance(motion.payload) ? 1 : 0;
  const double s0 = StandstillDistance(motion.payload);
  return std::clamp((SlowDistance(motion) - d) / (SlowDistance(motion) - s0), 0.0, 1.0);
}

std::unique_ptr<SsmLaw> MakeIso15066SpeedLaw(const SsmConfig& config,
                                             const StoppingModel& stopping) {
  return std::make_unique<Iso15066SpeedLaw>(config, stopping);
}

}  // namespace hrc
