#include "hrc/perception/tracker.h"

#include <cmath>

namespace hrc {
namespace {

// the tracker's stream is its own: the human's stream (and so the episode) is unchanged by it
constexpr uint64_t kTrackerStream = 0x7472616b65720001ULL;  // "tracker"

// small slack so that sample times that are multiples of the tick land on the tick
constexpr double kTimeSlack = 1e-9;

}  // namespace

void Tracker::Reset(uint64_t seed, double t, const Point2& position, TrackerState* s) const {
  Start(t, {t, position}, s);
  s->rng.Seed(seed ^ kTrackerStream);
}

void Tracker::Start(double t, const Measurement& first, TrackerState* s) const {
  *s = TrackerState();
  s->arrived.Push(first);
  s->last_arrival_t = t;
  s->next_sample_t = t + 1 / config_.rate_hz;
}

void Tracker::Arrive(double t, const Measurement& m, TrackerState* s) const {
  s->arrived.Push(m);
  s->last_arrival_t = t;
  // keep one measurement older than the velocity window (the far end of the difference)
  const double window = config_.intent_speed_window_s;
  while (s->arrived.count > 2 && s->arrived.back().t - s->arrived.at(1).t >= window) {
    s->arrived.Pop();
  }
}

bool Tracker::Step(double t, const Point2& position, TrackerState* s,
                   std::vector<Measurement>* delivered) const {
  // take a measurement if one is due
  if (t + kTimeSlack >= s->next_sample_t) {
    s->next_sample_t += 1 / config_.rate_hz;
    if (s->next_sample_t <= t) s->next_sample_t = t + 1 / config_.rate_hz;
    if (t < s->dropout_until) {
      ++s->dropped;
    } else if (config_.dropout_prob > 0 && s->rng.Uniform() < config_.dropout_prob) {
      // a dropout starts: this measurement and those of the next while are lost
      s->dropout_until = t + s->rng.Exponential(config_.dropout_mean_s);
      ++s->dropped;
    } else {
      Measurement m{t, position};
      if (config_.noise_std > 0) {
        m.position[0] += config_.noise_std * s->rng.Normal();
        m.position[1] += config_.noise_std * s->rng.Normal();
      }
      s->in_flight.Push(m);
      ++s->measurements;
    }
  }
  // deliver what has arrived
  bool fresh = false;
  while (s->in_flight.count > 0 && s->in_flight.front().t + config_.latency_s <= t + kTimeSlack) {
    Arrive(t, s->in_flight.front(), s);
    if (delivered) delivered->push_back(s->in_flight.front());
    s->in_flight.Pop();
    fresh = true;
  }
  return fresh;
}

TrackerView Tracker::View(const TrackerState& s, double t, bool fresh) const {
  TrackerView v;
  const Measurement& last = s.arrived.back();
  v.position = last.position;
  v.measured_t = last.t;
  v.age_s = t - last.t;
  v.fresh = fresh;
  if (s.arrived.count >= 2) {
    const Measurement& first = s.arrived.front();
    const double dt = last.t - first.t;
    if (dt > 0) {
      v.velocity = {(last.position[0] - first.position[0]) / dt,
                    (last.position[1] - first.position[1]) / dt};
    }
  }
  return v;
}

}  // namespace hrc
