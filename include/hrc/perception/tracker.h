// A human tracker as a real cell has one (a camera or lidar tracker): position measurements
// sampled at a fixed rate, with Gaussian noise, a latency and dropouts (docs/DESIGN.md#perception).
// Its state is a value (TrackerState); the Tracker is immutable.
#ifndef HRC_PERCEPTION_TRACKER_H_
#define HRC_PERCEPTION_TRACKER_H_

#include <array>
#include <cstdint>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/rng.h"
#include "hrc/twin/layout.h"

namespace hrc {

// One position measurement: where the human was measured (noisy) and when it was there.
struct Measurement {
  double t = 0;
  Point2 position{};
};

template <typename V>
void Fields(V& v, Measurement& s) {
  v(s.t, s.position);
}

// A fixed-capacity ring of measurements, oldest first (a value: no heap memory).
template <int N>
struct MeasurementRing {
  std::array<Measurement, N> item{};
  int head = 0, count = 0;

  void Push(const Measurement& m) {
    if (count == N) head = (head + 1) % N, --count;
    item[(head + count) % N] = m;
    ++count;
  }
  void Pop() { head = (head + 1) % N, --count; }
  const Measurement& front() const { return item[head]; }
  const Measurement& back() const { return item[(head + count - 1) % N]; }
  const Measurement& at(int i) const { return item[(head + i) % N]; }
};

template <typename V, int N>
void Fields(V& v, MeasurementRing<N>& s) {
  v(s.item, s.head, s.count);
}

// The measurements the velocity estimate spans at most.
inline constexpr int kVelocityHistory = 64;

// Everything that determines the tracker's future and what it reports.
struct TrackerState {
  MeasurementRing<kMaxMeasurementsInFlight + 1> in_flight;  // taken, not yet arrived
  MeasurementRing<kVelocityHistory> arrived;                // arrived, within the velocity window
  double next_sample_t = 0;
  double dropout_until = -1;  // no measurement is taken before this time
  double last_arrival_t = 0;  // when the latest measurement arrived
  long measurements = 0;      // taken (not dropped) since the reset
  long dropped = 0;           // sample times that fell in a dropout
  Rng rng;                    // the tracker's own stream (noise, dropouts)
};

template <typename V>
void Fields(V& v, TrackerState& s) {
  v(s.in_flight, s.arrived, s.next_sample_t, s.dropout_until, s.last_arrival_t, s.measurements,
    s.dropped, s.rng);
}

// What the tracker reports now: the latest arrived measurement and a velocity from the
// measurements of the last perception.intent_speed_window_s.
struct TrackerView {
  Point2 position{};
  Point2 velocity{};
  double measured_t = 0;  // when the reported position was true
  double age_s = 0;       // now minus measured_t: latency plus time since the last arrival
  bool fresh = false;     // a measurement arrived at this tick
};

// The tracker. Immutable; safe to share between threads.
class Tracker {
 public:
  explicit Tracker(const PerceptionConfig& config) : config_(config) {}

  // Starts tracking at time `t` with the human at `position`: seeds the tracker's stream and
  // delivers one exact measurement (the cell knows where the operator starts).
  void Reset(uint64_t seed, double t, const Point2& position, TrackerState* s) const;

  // Starts tracking at time `t` from measurement `first` (taken at first.t <= t), without a
  // stream: the state of a tracker that only receives measurements (Arrive), as hrc_serve keeps
  // one per cell session from a real tracker's output.
  void Start(double t, const Measurement& first, TrackerState* s) const;

  // Advances to time `t` (a control tick) with the human truly at `position`: takes a
  // measurement if one is due (unless a dropout is running or starts), and delivers those whose
  // latency has passed (through Arrive; appended to `delivered` if given). Returns true if a
  // measurement arrived.
  bool Step(double t, const Point2& position, TrackerState* s,
            std::vector<Measurement>* delivered = nullptr) const;

  // Delivers measurement `m` at time `t` (its arrival): the latest report from now on; the
  // velocity window drops what it no longer spans.
  void Arrive(double t, const Measurement& m, TrackerState* s) const;

  // Returns what the tracker reports at time `t`.
  TrackerView View(const TrackerState& s, double t, bool fresh = false) const;

  const PerceptionConfig& config() const { return config_; }

 private:
  PerceptionConfig config_;
};

}  // namespace hrc

#endif  // HRC_PERCEPTION_TRACKER_H_
