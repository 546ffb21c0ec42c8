// ssm.model zones: the constant protective separation distance of iso15066 with a staircase
// override (one fixed speed in the slowing zone).
#ifndef HRC_TWIN_SSM_ZONES_H_
#define HRC_TWIN_SSM_ZONES_H_

#include <memory>

#include "hrc/twin/ssm_iso15066.h"

namespace hrc {

// The zone law: Iso15066Law's S_p, slowing distance and proximity, with the target override 0
// below S_p, ssm.zone_slow_override between S_p and S_p + ssm.slow_margin, and 1 beyond.
class ZonesLaw : public Iso15066Law {
 public:
  // Builds the law of `config`.
  explicit ZonesLaw(const SsmConfig& config) : Iso15066Law(config) {}

  double TargetOverride(double d, const SsmMotion& motion) const override;
};

// Returns the ZonesLaw of `config` (the registry's factory; `stopping` is not read).
std::unique_ptr<SsmLaw> MakeZonesLaw(const SsmConfig& config, const StoppingModel& stopping);

}  // namespace hrc

#endif  // HRC_TWIN_SSM_ZONES_H_
