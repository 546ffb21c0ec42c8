// What a real cell can sense besides the position tracker: area scanners at the stations, the
// line's own signals, a camera's activity recognition and an operator's "done" signal. Each
// sensor samples at a fixed rate (or on its event), degrades the truth as its kind does (misses,
// a confusion matrix, a send probability) and delivers each reading after a latency. Each model
// is immutable and its state a value (a fixed-size ring of readings in flight, its own random
// stream), as the tracker's (tracker.h). Not yet part of an observation layout (issue 40, "sensors
// as data", wires them into perception.sensors and the goal filter).
#ifndef HRC_PERCEPTION_SENSORS_H_
#define HRC_PERCEPTION_SENSORS_H_

#include <array>
#include <cstdint>
#include <vector>

#include "hrc/base/rng.h"
#include "hrc/twin/human.h"
#include "hrc/twin/layout.h"
#include "hrc/twin/process.h"

namespace hrc {

// Readings one sensor may have in flight at once: rate_hz * latency_s must stay below it.
inline constexpr int kMaxSensorInFlight = 64;

// A fixed-capacity ring of readings in flight, oldest first: each available from `t`.
template <typename T>
struct SensorRing {
  struct Item {
    double t = 0;
    T value{};
  };
  std::array<Item, kMaxSensorInFlight> item{};
  int head = 0, count = 0;

  void Push(double t, const T& value) {
    if (count == kMaxSensorInFlight) head = (head + 1) % kMaxSensorInFlight, --count;
    item[(head + count) % kMaxSensorInFlight] = {t, value};
    ++count;
  }
  // Moves every reading available by time `t` into `latest` (the newest last); returns how many.
  int Deliver(double t, T* latest) {
    int n = 0;
    while (count > 0 && item[head].t <= t + 1e-9) {
      *latest = item[head].value;
      head = (head + 1) % kMaxSensorInFlight, --count, ++n;
    }
    return n;
  }
};

// When a sampled sensor reads: at t0 + k / rate_hz (k = 0, 1, ... from its reset at t0, as
// counted samples, so that the times do not drift), each reading taken at the first control
// tick at or after its time and delivered latency_s after its time.
struct SensorTiming {
  double rate_hz = 10;
  double latency_s = 0.2;
};

// Throws std::invalid_argument naming `what` unless rate_hz is in (0, 1000], latency_s in
// [0, 10] and rate_hz * latency_s below kMaxSensorInFlight.
void CheckSensorTiming(const SensorTiming& t, const char* what);

// --- zone scanners: who stands at a station ---

// One area scanner per zone of the layout: a zone reads occupied while the human stands within
// radius_m of its work point; a reading of an occupied zone is missed (reads free) with
// probability miss_rate. Free zones never read occupied.
struct ZoneScannerConfig {
  SensorTiming timing;
  double miss_rate = 0.05;
  double radius_m = 0.5;
};

struct ZoneScannerState {
  SensorRing<uint32_t> in_flight;  // one bit per zone
  uint32_t occupied = 0;           // the latest delivered reading
  double t0 = 0;
  long next_sample = 0;
  long readings = 0, misses = 0;
  Rng rng;
};

class ZoneScanners {
 public:
  // One scanner per zone of `layout`. Throws std::invalid_argument for a configuration out of
  // range or more than 32 zones.
  ZoneScanners(const ZoneScannerConfig& config, const CellLayout& layout);

  // Starts at time `t` with nothing in flight and every zone free; seeds the stream.
  void Reset(uint64_t seed, double t, ZoneScannerState* s) const;
  // Advances to time `t` with the human at `position`: takes the readings due and delivers
  // those whose latency has passed. Returns true if a reading arrived.
  bool Step(double t, const Point2& position, ZoneScannerState* s) const;

 private:
  ZoneScannerConfig config_;
  std::vector<Point2> zones_;
};

// --- activity recognition: a noisy label of the human's task ---

// A camera's task label: a reading of true task i reports task j with probability
// confusion[i][j] (each row sums to 1; a square matrix over the cell's tasks).
struct ActivityConfig {
  SensorTiming timing;
  std::vector<std::vector<double>> confusion;

  // Returns a confusion matrix over `n` tasks that reports the true task with probability
  // `accuracy` and each other task with (1 - accuracy) / (n - 1).
  static std::vector<std::vector<double>> Uniform(int n, double accuracy);
};

struct ActivityState {
  SensorRing<int> in_flight;
  int reported = -1;  // the latest delivered label (-1 before the first)
  double t0 = 0;
  long next_sample = 0;
  Rng rng;
};

class ActivityRecognizer {
 public:
  // Throws std::invalid_argument for a timing out of range, a matrix that is not square over
  // `num_tasks` tasks or a row that is not a distribution.
  ActivityRecognizer(const ActivityConfig& config, int num_tasks);

  void Reset(uint64_t seed, double t, ActivityState* s) const;
  // Advances to time `t` with the human truly at task `task`. Returns true if a label arrived.
  bool Step(double t, int task, ActivityState* s) const;

 private:
  ActivityConfig config_;
  int num_tasks_;
};

// --- the operator's signal: "done" when a task ends ---

// A wearable or an HMI button: when the human ends a task, a "done" event naming it is sent with
// probability send_probability and arrives latency_s later.
struct OperatorSignalConfig {
  double latency_s = 0.1;
  double send_probability = 0.8;
};

struct OperatorSignalState {
  SensorRing<int> in_flight;  // the task that ended
  int last_done = -1;         // the latest delivered event's task (-1 before the first)
  double last_done_t = -1;    // when it arrived
  long tasks_seen = 0;        // the human's tasks_started at the last step
  int task = -1;              // and its task then
  long sent = 0, ended = 0;
  Rng rng;
};

class OperatorSignal {
 public:
  explicit OperatorSignal(const OperatorSignalConfig& config);

  // Starts at time `t` with the human at its current task (`h`).
  void Reset(uint64_t seed, double t, const HumanState& h, OperatorSignalState* s) const;
  // Advances to time `t` with the human `h` (a task ended when h.tasks_started grew). Returns
  // how many events arrived.
  int Step(double t, const HumanState& h, OperatorSignalState* s) const;

 private:
  OperatorSignalConfig config_;
};

// --- the line's own signals: feeder levels, box present, lid closed ---

// The line state as the cell's PLC reads it: sampled at its rate, delivered after its latency.
struct ProcessSignalConfig {
  SensorTiming timing{20, 0.05};
};

struct ProcessSignalState {
  SensorRing<ProcessState> in_flight;
  ProcessState reported;  // the latest delivered reading
  double t0 = 0;
  long next_sample = 0;
};

class ProcessSignals {
 public:
  explicit ProcessSignals(const ProcessSignalConfig& config);

  // Starts at time `t` reading `line` (the cell knows its line at the start).
  void Reset(double t, const ProcessState& line, ProcessSignalState* s) const;
  // Advances to time `t` with the line at `line`. Returns true if a reading arrived.
  bool Step(double t, const ProcessState& line, ProcessSignalState* s) const;

 private:
  ProcessSignalConfig config_;
};

}  // namespace hrc

#endif  // HRC_PERCEPTION_SENSORS_H_
