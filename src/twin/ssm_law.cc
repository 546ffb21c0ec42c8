// The SSM registry: every model by its `ssm.model` name, one explicit row each (no static
// self-registration, so the list is the one place that says which models exist).
#include "hrc/twin/ssm_law.h"

#include <stdexcept>

#include "hrc/twin/ssm_iso15066.h"
#include "hrc/twin/ssm_iso15066_speed.h"
#include "hrc/twin/ssm_zones.h"

namespace hrc {

const std::vector<SsmLawEntry>& SsmLaws() {
  static const std::vector<SsmLawEntry> laws = {
      // name, config value, reads ssm.stopping_table, factory
      {"iso15066", SsmModel::kIso15066, false, &MakeIso15066Law},
      {"zones", SsmModel::kZones, false, &MakeZonesLaw},
      {"iso15066_speed", SsmModel::kIso15066Speed, true, &MakeIso15066SpeedLaw},
  };
  return laws;
}

const SsmLawEntry* FindSsmLaw(const std::string& name) {
  for (const SsmLawEntry& e : SsmLaws()) {
    if (name == e.name) return &e;
  }
  return nullptr;
}

const SsmLawEntry& SsmLawOf(SsmModel model) {
  for (const SsmLawEntry& e : SsmLaws()) {
    if (e.model == model) return e;
  }
  throw std::logic_error("SsmLawOf: ssm.model value " + std::to_string(static_cast<int>(model)) +
                         " has no row in the SSM registry (src/twin/ssm_law.cc)");
}

std::shared_ptr<const SsmLaw> MakeSsmLaw(const SsmConfig& config, const StoppingModel& stopping) {
  return SsmLawOf(config.model).make(config, stopping);
}

}  // namespace hrc
