// What the robot carries and how it stops: the stopping table of ISO 10218-1 Annex B (stopping
// time and distance measured per payload, speed and extension), written by hrc_commission and
// read by the speed-dependent SSM (ssm.model: iso15066_speed) as its stopping model.
#ifndef HRC_TWIN_STOPPING_H_
#define HRC_TWIN_STOPPING_H_

#include <array>
#include <string>
#include <vector>

#include "hrc/base/config.h"

namespace hrc {

// What the robot carries.
enum class Payload : int { kNone = 0, kPiece, kBox, kCrate };
constexpr int kNumPayloads = 4;
constexpr std::array<Payload, kNumPayloads> kPayloads = {Payload::kNone, Payload::kPiece,
                                                         Payload::kBox, Payload::kCrate};

// Returns the payload's name in tables and configs: none, piece, box, crate.
const char* PayloadName(Payload payload);

// Returns the index of `payload` in per-payload arrays (kPayloads order).
int PayloadIndex(Payload payload);

// Returns the mass (kg) `process` gives `payload` (process.*_mass; 0 for none).
double PayloadMass(const ProcessConfig& process, Payload payload);

// Returns the config key of `payload`'s mass, e.g. "process.box_mass" ("" for none).
const char* PayloadMassKey(Payload payload);

// One measured protective stop: the robot moved one axis at a share of its speed limit, a stop
// was commanded, and the arm was followed until at rest.
struct StopMeasurement {
  Payload payload = Payload::kNone;
  double mass_kg = 0;         // the payload's simulated mass
  std::string extension;      // the arm's pose: short (tucked) or long (stretched)
  std::string axis;           // the joint that moved (rail, shoulder_pan, shoulder_lift, elbow)
  double speed_share = 0;     // of the axis's speed limit (robot.rail_vmax or robot.joint_vmax)
  double t_stop_s = 0;        // ssm.t_stop the stop ramp ran with
  double tcp_speed = 0;       // m/s of the TCP when the stop was commanded
  double worst_speed = 0;     // m/s of the fastest tracked point of the arm then
  double stop_time_s = 0;     // from the command until every joint is at rest
  double tcp_distance = 0;    // m the TCP travelled meanwhile (path length)
  double worst_distance = 0;  // m the farthest-travelling point of the arm travelled
  std::string worst_point;    // which point that was (a geom's end, or the TCP)
  double stop_ratio_s = 0;    // the largest stopping distance per m/s of onset speed of any point
};

// The stopping behaviour the SSM assumes, per payload (kPayloads order): the time from a stop
// command until the robot is at rest (T_s) and the stopping distance per m/s of speed (S_s / v).
struct StoppingModel {
  std::array<double, kNumPayloads> time_s{};
  std::array<double, kNumPayloads> distance_per_speed_s{};
  bool operator==(const StoppingModel&) const = default;
};

// Returns the stopping model of a robot that follows the SSM's ramp exactly (the kinematic twin):
// at rest after T_s = `t_stop`, having covered S_s = v T_s / 2.
StoppingModel RampStopping(double t_stop);

// Returns the conservative fit of `rows`: per payload the longest stopping time and the largest
// stopping distance per m/s measured with it. Throws ConfigError naming `source` if a payload
// has no row.
StoppingModel FitStopping(const std::vector<StopMeasurement>& rows, const std::string& source);

// Returns `rows` as CSV with a header (the format ReadStoppingTable reads).
std::string StoppingCsv(const std::vector<StopMeasurement>& rows);

// Returns `rows` as a Markdown table (the Annex B table, one row per stop).
std::string StoppingMarkdown(const std::vector<StopMeasurement>& rows);

// Reads a stopping table written by StoppingCsv. Throws ConfigError naming the file, the line
// and the problem (a missing column, a value that is not a number, a number outside its column's
// bound, named with its unit and what it stands for, e.g. a stop time over 10 s or a mass over
// kMaxPayloadKg; an unknown payload). Every cell an error names is escaped (PrintableLine).
std::vector<StopMeasurement> ReadStoppingTable(const std::string& path);

}  // namespace hrc

#endif  // HRC_TWIN_STOPPING_H_
