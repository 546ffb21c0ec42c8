#include "hrc/perception/sensors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "palletizing.h"
#include "test_util.h"

namespace hrc {
namespace {

const CellLayout& Layout() { return hrc_test::Cell()->layout(); }

// control ticks of 0.01 s from `from` to `to` (both included), as integers to avoid drift
template <typename F>
void Ticks(int from, int to, F&& f) {
  for (int k = from; k <= to; ++k) f(k * 0.01);
}

TEST(SensorsTest, ZoneScannerReportsArrivalOneLatencyAfterTheFirstSampleInside) {
  // 10 Hz, 0.25 s latency, no misses: the human steps into feeder A's zone at t = 1.03; the
  // first sample inside is t = 1.1, delivered at t = 1.35
  ZoneScannerConfig c;
  c.timing = {10, 0.25};
  c.miss_rate = 0;
  ZoneScanners scanners(c, Layout());
  ZoneScannerState s;
  scanners.Reset(1, 0, &s);
  const Point2 away = {Layout().zone[kZoneFeederA][0], Layout().zone[kZoneFeederA][1] - 5};
  const Point2 inside = Layout().zone[kZoneFeederA];
  const uint32_t bit = 1u << kZoneFeederA;
  Ticks(0, 200, [&](double t) {
    scanners.Step(t, t < 1.03 - 1e-9 ? away : inside, &s);
    if (t < 1.35 - 1e-9) {
      EXPECT_EQ(s.occupied & bit, 0u) << "t = " << t;
    } else {
      EXPECT_EQ(s.occupied, bit) << "t = " << t;  // only feeder A's zone
    }
  });
  // left at t = 2.01: the sample at 2.1 reads free, delivered at 2.35
  Ticks(201, 300, [&](double t) {
    scanners.Step(t, away, &s);
    EXPECT_EQ(s.occupied & bit, t < 2.35 - 1e-9 ? bit : 0u) << "t = " << t;
  });
}

TEST(SensorsTest, ZoneScannerMissesAtItsRate) {
  // miss_rate 0.3 over 20,000 samples of an occupied zone: 0.3 within 4 standard deviations
  // (sqrt(0.3 * 0.7 / 20000) = 0.0032); a free zone never reads occupied
  ZoneScannerConfig c;
  c.timing = {100, 0};
  c.miss_rate = 0.3;
  ZoneScanners scanners(c, Layout());
  ZoneScannerState s;
  scanners.Reset(7, 0, &s);
  const uint32_t bit = 1u << kZoneSlotL;
  long seen = 0;
  Ticks(1, 20000, [&](double t) {
    scanners.Step(t, Layout().zone[kZoneSlotL], &s);
    seen += (s.occupied & bit) != 0;
    EXPECT_EQ(s.occupied & ~bit, 0u);
  });
  EXPECT_EQ(s.readings, 20001);  // the sample at t = 0 too
  EXPECT_NEAR(double(s.misses) / s.readings, 0.3, 4 * 0.0032);
  EXPECT_NEAR(double(seen) / 20000, 0.7, 4 * 0.0032);
}

TEST(SensorsTest, ActivityLabelsFollowTheConfusionMatrix) {
  // two tasks: true 0 reads 0 with 0.8, true 1 reads 1 with 0.9; 10,000 labels each
  ActivityConfig c;
  c.timing = {50, 0.1};
  c.confusion = {{0.8, 0.2}, {0.1, 0.9}};
  ActivityRecognizer camera(c, 2);
  for (int truth = 0; truth < 2; ++truth) {
    ActivityState s;
    camera.Reset(11 + truth, 0, &s);
    long same = 0, labels = 0;
    // the label of the sample at t arrives at t + 0.1: none before
    camera.Step(0.09, truth, &s);
    EXPECT_EQ(s.reported, -1);
    Ticks(10, 20009, [&](double t) {
      if (camera.Step(t, truth, &s)) same += s.reported == truth, ++labels;
    });
    EXPECT_EQ(labels, 10000);  // one label every 0.02 s
    const double p = truth == 0 ? 0.8 : 0.9;
    EXPECT_NEAR(double(same) / labels, p, 4 * std::sqrt(p * (1 - p) / labels));
  }
  const auto u = ActivityConfig::Uniform(4, 0.7);
  EXPECT_DOUBLE_EQ(u[2][2], 0.7);
  EXPECT_DOUBLE_EQ(u[2][0], 0.1);
}

TEST(SensorsTest, OperatorSignalSendsDoneAtItsProbabilityAfterItsLatency) {
  OperatorSignalConfig c;
  c.latency_s = 0.3;
  c.send_probability = 0.6;
  OperatorSignal button(c);
  HumanState h;
  h.task = 2;
  h.tasks_started = 1;
  OperatorSignalState s;
  button.Reset(5, 0, h, &s);
  long arrived = 0;
  double t = 0;
  for (int k = 0; k < 5000; ++k) {
    // a task ends every second: the event of the task that ended arrives 0.3 s later, or never
    t = k + 1.0;
    const int ended = h.task;
    ++h.tasks_started;
    h.task = (h.task + 1) % 5;
    const long sent_before = s.sent;
    EXPECT_EQ(button.Step(t, h, &s), 0);
    if (s.sent > sent_before) {
      EXPECT_EQ(button.Step(t + 0.29, h, &s), 0);
      EXPECT_EQ(button.Step(t + 0.3, h, &s), 1);
      EXPECT_EQ(s.last_done, ended);
      ++arrived;
    }
  }
  EXPECT_EQ(s.ended, 5000);
  EXPECT_EQ(arrived, s.sent);
  EXPECT_NEAR(double(s.sent) / s.ended, 0.6, 4 * std::sqrt(0.6 * 0.4 / 5000));
}

TEST(SensorsTest, ProcessSignalsShowALevelOneLatencyAfterTheSampleThatSawIt) {
  // 20 Hz, 0.05 s: feeder A is loaded from 3 to 4 at t = 0.52; the sample at 0.55 sees it,
  // delivered at 0.60
  ProcessSignals plc(ProcessSignalConfig{{20, 0.05}});
  Process process{ProcessConfig{}};
  ProcessState line = process.Initial();
  Line(&line).feeder(kTypeA) = 3;
  ProcessSignalState s;
  plc.Reset(0, line, &s);
  Ticks(1, 100, [&](double t) {
    if (std::fabs(t - 0.52) < 1e-9) Line(&line).feeder(kTypeA) = 4;
    plc.Step(t, line, &s);
    EXPECT_EQ(Line(s.reported).feeder(kTypeA), t < 0.60 - 1e-9 ? 3 : 4) << "t = " << t;
  });
}

TEST(SensorsTest, StateIsAValue) {
  ZoneScannerConfig c;
  c.timing = {30, 0.2};
  c.miss_rate = 0.5;
  ZoneScanners scanners(c, Layout());
  ZoneScannerState a;
  scanners.Reset(3, 0, &a);
  Ticks(0, 50, [&](double t) { scanners.Step(t, Layout().zone[kZoneSlotL], &a); });
  ZoneScannerState b = a;  // a copy has the same future (its stream and readings in flight)
  Ticks(51, 400, [&](double t) {
    scanners.Step(t, Layout().zone[kZoneSlotL], &a);
    scanners.Step(t, Layout().zone[kZoneSlotL], &b);
    ASSERT_EQ(a.occupied, b.occupied);
  });
  EXPECT_EQ(a.misses, b.misses);
}

TEST(SensorsTest, BadSettingsAreRefusedNamingTheSensor) {
  ZoneScannerConfig z;
  z.miss_rate = 1.5;
  EXPECT_THROW(ZoneScanners(z, Layout()), std::invalid_argument);
  z.miss_rate = 0;
  z.timing = {100, 1.0};  // 100 readings in flight
  try {
    ZoneScanners bad(z, Layout());
    FAIL() << "accepted 100 readings in flight";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zone scanners"), std::string::npos) << e.what();
  }
  ActivityConfig a;
  a.confusion = {{0.5, 0.4}, {0, 1}};  // a row summing to 0.9
  EXPECT_THROW(ActivityRecognizer(a, 2), std::invalid_argument);
  a.confusion = {{1, 0}, {0, 1}};
  EXPECT_THROW(ActivityRecognizer(a, 3), std::invalid_argument);  // not over the cell's tasks
  EXPECT_THROW(OperatorSignal(OperatorSignalConfig{0.1, -0.1}), std::invalid_argument);
  EXPECT_THROW(ProcessSignals(ProcessSignalConfig{{0, 0.1}}), std::invalid_argument);
}

}  // namespace
}  // namespace hrc
