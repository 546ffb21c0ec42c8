#include "hrc/twin/ssm_iso15066.h"

#include <algorithm>

namespace hrc {

Iso15066Law::Iso15066Law(const SsmConfig& c) : config_(c) {
  const double stopping_distance = c.v_robot * c.t_stop / 2;
  protective_distance_ = c.v_human * (c.t_reaction + c.t_stop) + c.v_robot * c.t_reaction +
                         stopping_distance + c.c_intrusion + c.z_human + c.z_robot;
}

double Iso15066Law::ProtectiveDistance(double, Payload) const { return protective_distance_; }

double Iso15066Law::SlowDistance(const SsmMotion&) const { return slow_distance(); }

double Iso15066Law::FreeDistance(double, Payload) const { return slow_distance(); }

double Iso15066Law::TargetOverride(double d, const SsmMotion&) const {
  if (d < protective_distance_) return 0;
  if (d >= slow_distance()) return 1;
  return (d - protective_distance_) / config_.slow_margin;
}

double Iso15066Law::Proximity(double d, const SsmMotion&) const {
  return std::clamp((slow_distance() - d) / config_.slow_margin, 0.0, 1.0);
}

std::unique_ptr<SsmLaw> MakeIso15066Law(const SsmConfig& config, const StoppingModel&) {
  return std::make_unique<Iso15066Law>(config);
}

}  // namespace hrc
