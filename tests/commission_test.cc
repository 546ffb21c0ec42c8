#include "hrc/eval/commission.h"

#include <gtest/gtest.h>

#include <string>

#include "test_util.h"

namespace hrc {
namespace {

class CommissionTest : public hrc_test::MujocoTest {
 protected:
  // one stop of the shoulder at full speed, arm stretched, with and without `payloads`
  static std::vector<StopMeasurement> Measure(const Config& config, std::vector<Payload> payloads) {
    CommissionSettings s;
    s.payloads = std::move(payloads);
    s.extensions = {"long"};
    s.axes = {"shoulder_pan"};
    s.speed_shares = {1.0};
    return MeasureStopping(config, s);
  }
};

TEST_F(CommissionTest, AHeavierPayloadStopsLaterAndFarther) {
  Config config = hrc_test::MakeConfig({"process.box_mass=1", "process.crate_mass=8"});
  const std::vector<StopMeasurement> rows =
      Measure(config, {Payload::kNone, Payload::kBox, Payload::kCrate});
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].mass_kg, 8);
  for (int i = 1; i < 3; ++i) {
    EXPECT_GT(rows[i].stop_time_s, rows[i - 1].stop_time_s) << PayloadName(rows[i].payload);
    EXPECT_GT(rows[i].stop_ratio_s, rows[i - 1].stop_ratio_s) << PayloadName(rows[i].payload);
  }
  // the crate reaches farther out, so its worst point travels farthest
  EXPECT_GT(rows[2].worst_distance, rows[0].worst_distance);
  // a massless payload stops as the bare arm does, but its larger body sweeps farther
  config.process.crate_mass = 0;
  const std::vector<StopMeasurement> massless = Measure(config, {Payload::kCrate});
  EXPECT_LT(massless[0].stop_time_s, rows[2].stop_time_s);
}

TEST_F(CommissionTest, TheDynamicStopTakesAtLeastTheRamp) {
  // the servos follow the SSM's ramp with a lag: at rest no sooner than T_s after the command,
  // having travelled at least the ramp's v T_s / 2
  Config config = hrc_test::MakeConfig();
  const std::vector<StopMeasurement> rows = Measure(config, {Payload::kNone});
  const StopMeasurement& r = rows[0];
  const double dt = config.env.control_dt;
  EXPECT_GE(r.stop_time_s, config.ssm.t_stop - dt);
  EXPECT_LT(r.stop_time_s, 1.5);
  // full pan speed (1.6 rad/s) with the arm stretched moves the TCP at over 1.5 m/s
  EXPECT_GT(r.tcp_speed, 1.5);
  EXPECT_GE(r.tcp_distance, 0.9 * r.tcp_speed * config.ssm.t_stop / 2);
  EXPECT_GE(r.stop_ratio_s, 0.9 * config.ssm.t_stop / 2);
  EXPECT_GE(r.worst_distance, r.tcp_distance);
  EXPECT_GE(r.worst_speed, r.tcp_speed);
}

TEST_F(CommissionTest, BadSettingsAreRefused) {
  CommissionSettings s;
  s.speed_shares = {0.5, 0};
  auto error_of = [](const CommissionSettings& s) {
    try {
      MeasureStopping(hrc_test::MakeConfig(), s);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of(s), "commission: a speed share must be in (0, 1], got 0");
  s.speed_shares = {0.5};
  s.axes = {"wrist_9"};
  EXPECT_EQ(error_of(s),
            "commission: unknown axis 'wrist_9' (one of: rail, shoulder_pan, shoulder_lift, "
            "elbow)");
  s.axes = {"rail"};
  s.extensions = {"medium"};
  EXPECT_EQ(error_of(s), "commission: unknown extension 'medium' (short or long)");
}

}  // namespace
}  // namespace hrc
