// Shared helpers of the HRC Twin tests.
#ifndef HRC_TESTS_TEST_UTIL_H_
#define HRC_TESTS_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/rng.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/motion.h"
#include "hrc/twin/twin.h"
#include "palletizing.h"

namespace hrc_test {

// A fixture that fails on any MuJoCo warning raised during the test.
class MujocoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    hrc::InstallMujocoHandlers();
    warnings_ = hrc::MujocoWarningCount();
  }
  void TearDown() override {
    EXPECT_EQ(hrc::MujocoWarningCount(), warnings_) << "MuJoCo raised warnings in this test";
  }

 private:
  int warnings_ = 0;
};

// The default config with `overrides` applied.
inline hrc::Config MakeConfig(const std::vector<std::string>& overrides = {}) {
  return hrc::LoadConfig("", overrides);
}

// The embedded cell, loaded once per test binary.
inline std::shared_ptr<const hrc::CellModel> Cell() {
  static auto cell = hrc::CellModel::Load("");
  return cell;
}

// A planner for the default robot config, built once per test binary.
inline std::shared_ptr<const hrc::Planner> DefaultPlanner() {
  static auto planner = std::make_shared<const hrc::Planner>(Cell(), hrc::RobotConfig{});
  return planner;
}

// The observable trajectory of a twin over some ticks: time, separation, override, the human's
// position, the order's progress, the joints and the halts, tick by tick.
struct Trace {
  std::vector<double> values;
  bool operator==(const Trace& o) const { return values == o.values; }
};

// Runs `twin` for `ticks` ticks from its current state, starting a random valid action (drawn
// with `action_seed`; never Wait) whenever it is idle, and returns what it showed.
inline Trace RunTicks(hrc::Twin* twin, int ticks, uint64_t action_seed) {
  Trace t;
  hrc::Rng rng(action_seed);
  for (int i = 0; i < ticks; ++i) {
    if (!twin->busy()) {
      // a valid productive action if any, else a tool change
      hrc::ActionMask mask = twin->process().Mask(twin->state());
      std::vector<int> valid;
      for (int a = 0; a < twin->process().num_actions(); ++a) {
        if (mask[a] && a != twin->process().cell().wait_action()) valid.push_back(a);
      }
      twin->StartAction(valid[rng.Next() % valid.size()]);
    }
    twin->Tick();
    t.values.push_back(twin->time());
    t.values.push_back(twin->separation());
    t.values.push_back(twin->speed_override());
    t.values.push_back(twin->human().position[0]);
    t.values.push_back(twin->human().position[1]);
    t.values.push_back(hrc::Line(twin->state()).placed(hrc::kTypeA) +
                       10 * hrc::Line(twin->state()).delivered());
    for (int j = 0; j < hrc::kRobotDof; ++j) {
      t.values.push_back(twin->data()->qpos[Cell()->qpos_adr[j]]);
    }
    t.values.push_back(twin->counters().halts);
  }
  return t;
}

}  // namespace hrc_test

#endif  // HRC_TESTS_TEST_UTIL_H_
