#include "hrc/twin/ssm_zones.h"

namespace hrc {

double ZonesLaw::TargetOverride(double d, const SsmMotion&) const {
  if (d < protective_distance()) return 0;
  if (d >= slow_distance()) return 1;
  return config().zone_slow_override;
}

std::unique_ptr<SsmLaw> MakeZonesLaw(const SsmConfig& config, const StoppingModel&) {
  return std::make_unique<ZonesLaw>(config);
}

}  // namespace hrc
