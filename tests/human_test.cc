#include "hrc/human.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hrc {
namespace {

TEST(HumanTest, StartsAtDeskWithOnlyDeskWorkPossible) {
  // at the start feeders are full, no box is full and both slots hold boxes: only desk work
  Process process{ProcessConfig{}};
  ProcessState s = process.Initial();
  Human h(HumanConfig{}, process);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    Rng rng(seed);
    h.Reset(s, &rng);
    EXPECT_EQ(h.task(), kDeskWork);
    EXPECT_EQ(h.target_zone(), kZoneDesk);
  }
}

TEST(HumanTest, LineStateRaisesTaskWeights) {
  Process process{ProcessConfig{}};
  HumanConfig config;
  config.weight_desk = {0.01, 0.01};
  Human h(config, process);
  ProcessState empty_slot = process.Initial();
  process.PickBox(&empty_slot, kRight);
  ProcessState full_box = process.Initial();
  for (int i = 0; i < 6; ++i) process.PlacePiece(&full_box, kLeft, kTypeA);
  int bring = 0, close = 0;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    h.Reset(empty_slot, &rng);
    bring += h.task() == kBringBoxR;
    h.Reset(full_box, &rng);
    close += h.task() == kCloseLidL;
    // tasks that the state does not call for are never drawn
    h.Reset(process.Initial(), &rng);
    EXPECT_EQ(h.task(), kDeskWork);
  }
  // weights 2..4 against 0.01 for desk work
  EXPECT_GE(bring, 195);
  EXPECT_GE(close, 195);
}

TEST(HumanTest, WalksAtDrawnSpeedAndAppliesEffect) {
  Process process{ProcessConfig{}};
  HumanConfig config;
  config.walk_speed = {1.2, 1.2};
  config.desk_s = {1.0, 1.0};
  config.weight_desk = {0.001, 0.001};
  Human h(config, process);
  ProcessState s = process.Initial();
  s.feeder[kTypeA] = 0;
  Rng rng(1);
  h.Reset(s, &rng);
  double max_speed = 0;
  bool restocked = false;
  for (int i = 0; i < 20000 && !restocked; ++i) {
    h.Step(0.02, &s, &rng);
    max_speed = std::max(max_speed, std::hypot(h.velocity()[0], h.velocity()[1]));
    restocked = s.feeder[kTypeA] == 12;
  }
  EXPECT_TRUE(restocked);
  EXPECT_NEAR(max_speed, 1.2, 1e-9);
}

TEST(HumanTest, SameSeedSameTrajectory) {
  Process process{ProcessConfig{}};
  Human a(HumanConfig{}, process), b(HumanConfig{}, process);
  ProcessState sa = process.Initial(), sb = sa;
  sa.feeder = sb.feeder = {2, 3};
  Rng ra(9), rb(9);
  a.Reset(sa, &ra);
  b.Reset(sb, &rb);
  for (int i = 0; i < 5000; ++i) {
    a.Step(0.02, &sa, &ra);
    b.Step(0.02, &sb, &rb);
    ASSERT_EQ(a.position(), b.position());
    ASSERT_EQ(a.task(), b.task());
  }
}

TEST(HumanTest, RouteAndTimeLeft) {
  Process process{ProcessConfig{}};
  HumanConfig config;
  config.desk_s = {0.1, 0.1};
  config.weight_desk = {0.001, 0.001};
  Human h(config, process);
  ProcessState s = process.Initial();
  s.feeder = {0, 12};
  Rng rng(2);
  h.Reset(s, &rng);
  while (h.task() != kRestockA) h.Step(0.02, &s, &rng);
  int zones[2];
  ASSERT_EQ(h.RemainingRoute(zones), 2);
  EXPECT_EQ(zones[0], kZoneShelf);
  EXPECT_EQ(zones[1], kZoneFeederA);
  EXPECT_GT(h.TaskTimeLeft(), 6.0);  // at least pick + load
}

}  // namespace
}  // namespace hrc
