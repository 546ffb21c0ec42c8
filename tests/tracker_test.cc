#include "hrc/perception/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace hrc {
namespace {

constexpr double kDt = 0.02;

PerceptionConfig Exact() {
  PerceptionConfig c;
  c.noise_std = 0;
  c.latency_s = 0;
  c.rate_hz = 10;
  c.dropout_prob = 0;
  return c;
}

// runs the tracker over `seconds` with the human walking along x at `speed` from x = 0;
// calls `each(t, true_x, view)` after every tick
template <typename F>
void Walk(const Tracker& tracker, double speed, double seconds, uint64_t seed, F each) {
  TrackerState s;
  tracker.Reset(seed, 0, {0, 0}, &s);
  const int ticks = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 1; i <= ticks; ++i) {
    const double t = i * kDt;
    const bool fresh = tracker.Step(t, {speed * t, 0}, &s);
    each(t, speed * t, tracker.View(s, t, fresh), s);
  }
}

TEST(TrackerTest, ExactTrackerReportsAtItsRate) {
  Tracker tracker(Exact());
  int fresh = 0;
  Walk(tracker, 1.0, 10, 1, [&](double t, double x, const TrackerView& v, const TrackerState&) {
    if (v.fresh) {
      ++fresh;
      EXPECT_NEAR(v.position[0], x, 1e-12);
      EXPECT_NEAR(v.age_s, 0, 1e-12);
    }
    // between measurements the report is the last one, aging
    EXPECT_LE(v.age_s, 0.1 + 1e-9);
    if (t > 1) {
      EXPECT_NEAR(v.velocity[0], 1.0, 1e-9);
    }
  });
  EXPECT_EQ(fresh, 100);  // 10 Hz for 10 s
}

TEST(TrackerTest, LatencyDelaysEveryMeasurement) {
  PerceptionConfig c = Exact();
  c.latency_s = 0.3;
  Tracker tracker(c);
  Walk(tracker, 1.0, 5, 1, [&](double t, double, const TrackerView& v, const TrackerState&) {
    if (v.fresh && t > 1) {
      // the position arriving now is where the human was 0.3 s ago
      EXPECT_NEAR(v.measured_t, t - 0.3, 1e-9);
      EXPECT_NEAR(v.position[0], t - 0.3, 1e-9);
    }
  });
}

TEST(TrackerTest, NoiseHasTheConfiguredStd) {
  PerceptionConfig c = Exact();
  c.noise_std = 0.05;
  Tracker tracker(c);
  double sum = 0, sum2 = 0;
  int n = 0;
  Walk(tracker, 0.5, 400, 7, [&](double, double, const TrackerView& v, const TrackerState&) {
    if (!v.fresh) return;
    const double e = v.position[0] - 0.5 * v.measured_t;
    sum += e, sum2 += e * e, ++n;
  });
  ASSERT_EQ(n, 4000);
  const double mean = sum / n, std = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0, 0.004);  // 4 standard errors
  EXPECT_NEAR(std, 0.05, 0.003);
}

TEST(TrackerTest, DropoutsMatchTheirProbabilityAndLength) {
  PerceptionConfig c = Exact();
  c.dropout_prob = 0.05;
  c.dropout_mean_s = 1.0;
  Tracker tracker(c);
  // gaps between arrivals: each dropout of length L loses about L * rate samples
  std::vector<double> gaps;
  double last = 0;
  TrackerState end;
  Walk(tracker, 0.1, 4000, 3, [&](double t, double, const TrackerView& v, const TrackerState& s) {
    if (v.fresh) {
      if (t - last > 0.1 + 1e-6) gaps.push_back(t - last - 0.1);
      last = t;
    }
    end = s;
  });
  // a dropout loses the sample that starts it and the E[ceil(10 L)] - 1 = 9.51 after it (L ~
  // Exp(1 s), 10 Hz); between dropouts (1 - p) / p = 19 samples arrive: 10.51 / 29.51 lost
  const double lost = double(end.dropped) / double(end.dropped + end.measurements);
  EXPECT_NEAR(lost, 0.356, 0.02);
  // the gap in arrivals: 1.051 s per dropout, back-to-back dropouts (p) merge: 1.051 / (1 - p)
  double mean_gap = 0;
  for (double g : gaps) mean_gap += g;
  mean_gap /= gaps.size();
  EXPECT_NEAR(mean_gap, 1.106, 0.1);
  EXPECT_GT(gaps.size(), 1000u);
}

TEST(TrackerTest, SameSeedSameMeasurementsAndStateIsAValue) {
  PerceptionConfig c;
  Tracker tracker(c);
  TrackerState a, b;
  tracker.Reset(5, 0, {0, 0}, &a);
  tracker.Reset(5, 0, {0, 0}, &b);
  TrackerState copy;
  for (int i = 1; i <= 2000; ++i) {
    const double t = i * kDt;
    tracker.Step(t, {std::sin(t), std::cos(t)}, &a);
    tracker.Step(t, {std::sin(t), std::cos(t)}, &b);
    if (i == 1000) copy = a;
  }
  EXPECT_EQ(tracker.View(a, 40).position, tracker.View(b, 40).position);
  // continuing from the copy gives the same future
  for (int i = 1001; i <= 2000; ++i) {
    const double t = i * kDt;
    tracker.Step(t, {std::sin(t), std::cos(t)}, &copy);
  }
  EXPECT_EQ(tracker.View(copy, 40).position, tracker.View(a, 40).position);
  EXPECT_EQ(copy.measurements, a.measurements);
}

TEST(TrackerTest, AReceivingTrackerFedTheDeliveriesReportsTheSame) {
  PerceptionConfig c;  // noise, latency and dropouts
  Tracker tracker(c);
  TrackerState sim, received;
  tracker.Reset(9, 0, {0.5, 0.5}, &sim);
  tracker.Start(0, {0, {0.5, 0.5}}, &received);
  std::vector<Measurement> delivered;
  int arrivals = 0;
  for (int i = 1; i <= 3000; ++i) {
    const double t = i * kDt;
    delivered.clear();
    const bool fresh = tracker.Step(t, {std::sin(t), 0.5 * t}, &sim, &delivered);
    EXPECT_EQ(fresh, !delivered.empty());
    for (const Measurement& m : delivered) tracker.Arrive(t, m, &received);
    arrivals += static_cast<int>(delivered.size());
    const TrackerView a = tracker.View(sim, t, fresh), b = tracker.View(received, t, fresh);
    ASSERT_EQ(a.position, b.position) << "tick " << i;
    ASSERT_EQ(a.velocity, b.velocity) << "tick " << i;
    ASSERT_EQ(a.age_s, b.age_s) << "tick " << i;
  }
  EXPECT_EQ(arrivals, sim.measurements - sim.in_flight.count);
}

}  // namespace
}  // namespace hrc
