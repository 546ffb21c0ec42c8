// Commissioning a protective stop on the twin (ISO 10218-1 Annex B): the robot moves one axis at
// a share of its speed limit, carrying each payload in a short and a long extension, a stop is
// commanded, and the stopping time and distance of the TCP and of the worst point of the arm are
// measured in dynamic mode. The table it gives is what the speed-dependent SSM reads
// (ssm.stopping_table).
#ifndef HRC_EVAL_COMMISSION_H_
#define HRC_EVAL_COMMISSION_H_

#include <functional>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/stopping.h"

namespace hrc {

// The axes a stop is measured on: the rail and the three largest arm joints.
constexpr const char* kCommissionAxes[] = {"rail", "shoulder_pan", "shoulder_lift", "elbow"};
// The arm's extensions: tucked (the home pose) and stretched (the arm horizontal).
constexpr const char* kCommissionExtensions[] = {"short", "long"};

// What to measure.
struct CommissionSettings {
  std::vector<double> speed_shares = {1.0 / 3, 2.0 / 3, 1.0};  // of the axes' speed limits
  std::vector<Payload> payloads = {Payload::kNone, Payload::kPiece, Payload::kBox, Payload::kCrate};
  std::vector<std::string> axes{std::begin(kCommissionAxes), std::end(kCommissionAxes)};
  std::vector<std::string> extensions{std::begin(kCommissionExtensions),
                                      std::end(kCommissionExtensions)};
  // the robot is at rest once no tracked point strays farther than this from where it stops
  // (m): the servos' ringing below it is not counted as motion
  double rest_distance = 0.005;
};

// Measures one protective stop per payload, extension, axis and speed share on a dynamic twin of
// `config` (env.physics is taken as dynamic; the payloads' masses are process.*_mass, the stop
// ramp ssm.t_stop, the robot's limits robot.*). The human stays far from the robot, so only the
// commanded stop slows it. `progress` (optional) is called after each stop with (done, total).
// Throws ConfigError for a speed share outside (0, 1], a rest distance outside (0, 0.1] m, or an
// unknown axis or extension.
std::vector<StopMeasurement> MeasureStopping(
    const Config& config, const CommissionSettings& settings,
    const std::function<void(int, int)>& progress = nullptr);

}  // namespace hrc

#endif  // HRC_EVAL_COMMISSION_H_
