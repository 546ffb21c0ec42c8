// Shared helpers of the HRC Twin tests.
#ifndef HRC_TESTS_TEST_UTIL_H_
#define HRC_TESTS_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell_model.h"
#include "hrc/twin/motion.h"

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

}  // namespace hrc_test

#endif  // HRC_TESTS_TEST_UTIL_H_
