// The SSM models behind one interface: an SsmLaw computes the protective separation distance, the
// target speed override and the proximity depth of one `ssm.model`, and the registry (ssm_law.cc)
// lists every model by its config name (docs/DESIGN.md#speed-and-separation-monitoring).
//
// Adding a model is a class deriving from SsmLaw in its own source file plus one row of the
// registry (and its name in the config's `ssm.model` choices, which SsmLawTest checks agree).
#ifndef HRC_TWIN_SSM_LAW_H_
#define HRC_TWIN_SSM_LAW_H_

#include <memory>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/stopping.h"

namespace hrc {

// The robot's motion towards the human, as the speed-dependent model reads it (ISO/TS 15066
// uses the speed of the robot in the direction of the operator; moving away counts as zero).
struct SsmMotion {
  double unit_speed = 0;  // m/s of the closest point towards the human at speed override 1
  double speed = 0;       // m/s of the closest point towards the human now (measured)
  Payload payload = Payload::kNone;
};

// The law of one SSM model: how the protective separation distance S_p, the target override and
// the proximity depth follow from the separation d and the robot's motion. The override ramp
// (ssm.t_stop, ssm.ramp_up) and the counters are the SSM's and the twin's, common to every model.
//
// Thread safety: a law is immutable after construction and holds no per-episode state (the
// override and everything else that changes in an episode live in the twin's copyable state), so
// one law may be shared by any number of Ssm copies, twins and threads.
class SsmLaw {
 public:
  virtual ~SsmLaw() = default;

  // Returns whether the law reads the robot's motion. The twin measures the closest point's speed
  // towards the human only for such a law; every other law is given a default SsmMotion (at rest,
  // no payload) and must not depend on it.
  virtual bool speed_dependent() const = 0;

  // Returns S_p, m, for a robot moving at `speed` m/s towards the human carrying `payload`.
  virtual double ProtectiveDistance(double speed, Payload payload) const = 0;

  // Returns the separation, m, below which the robot in `motion` is slowed.
  virtual double SlowDistance(const SsmMotion& motion) const = 0;

  // Returns the separation, m, at or beyond which the target override is 1 and the proximity 0
  // for a robot none of whose points moves faster than `max_unit_speed` m/s at override 1 while
  // carrying `payload`, nor slower than the law's nominal motion (the free-zone certificate skips
  // the SSM's distance on ticks a bound keeps beyond it).
  virtual double FreeDistance(double max_unit_speed, Payload payload) const = 0;

  // Returns the target override the law allows at separation `d` for the robot in `motion`, in
  // [0, 1].
  virtual double TargetOverride(double d, const SsmMotion& motion) const = 0;

  // Returns the proximity depth at separation `d` for the robot in `motion`, in [0, 1]: 0 where
  // the robot is not slowed, 1 where it is stopped (the proximity penalty integrates it).
  virtual double Proximity(double d, const SsmMotion& motion) const = 0;
};

// One row of the registry: a model's `ssm.model` name, its config value, whether it reads the
// stopping table (`ssm.stopping_table`), and how to build it.
struct SsmLawEntry {
  const char* name;
  SsmModel model;
  bool reads_stopping_table;
  // Returns the law of `config` with the stopping model `stopping` (which a law may ignore).
  std::unique_ptr<SsmLaw> (*make)(const SsmConfig& config, const StoppingModel& stopping);
};

// Returns the registry: one row per model, in the order the config lists its names.
const std::vector<SsmLawEntry>& SsmLaws();

// Returns the row named `name`, or nullptr for a name no model has.
const SsmLawEntry* FindSsmLaw(const std::string& name);

// Returns the row of `model`. Throws std::logic_error for a value without a row (a model added to
// the config's choices but not to the registry).
const SsmLawEntry& SsmLawOf(SsmModel model);

// Returns the law `config.model` names, built for `config` with the stopping model `stopping`.
// Throws std::logic_error as SsmLawOf does.
std::shared_ptr<const SsmLaw> MakeSsmLaw(const SsmConfig& config, const StoppingModel& stopping);

}  // namespace hrc

#endif  // HRC_TWIN_SSM_LAW_H_
