#include "hrc/twin/ssm_law.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "hrc/twin/ssm.h"

namespace hrc {
namespace {

// the names the config's `ssm.model` accepts, from its schema ("a | b | c")
std::vector<std::string> ConfigModelNames() {
  for (const ConfigKeyInfo& k : DescribeConfig(Config())) {
    if (k.key != "ssm.model") continue;
    std::vector<std::string> names;
    std::string rest = k.range;
    for (size_t bar; (bar = rest.find(" | ")) != std::string::npos; rest = rest.substr(bar + 3)) {
      names.push_back(rest.substr(0, bar));
    }
    names.push_back(rest);
    return names;
  }
  return {};
}

TEST(SsmLawTest, RegistryListsEveryModelNameTheConfigAccepts) {
  std::vector<std::string> registry;
  std::set<SsmModel> models;
  for (const SsmLawEntry& e : SsmLaws()) {
    registry.push_back(e.name);
    models.insert(e.model);
    // the name the config parses is the row's value, and the row is the one found by either key
    Config c;
    SetConfigKey("test", "ssm.model", e.name, &c);
    EXPECT_EQ(c.ssm.model, e.model) << e.name;
    EXPECT_EQ(FindSsmLaw(e.name), &e);
    EXPECT_EQ(&SsmLawOf(e.model), &e);
  }
  EXPECT_EQ(registry, ConfigModelNames());     // the same names in the same order
  EXPECT_EQ(models.size(), SsmLaws().size());  // one row per config value
  EXPECT_EQ(registry.front(), "iso15066");     // the default model first
  EXPECT_EQ(SsmLawOf(Config().ssm.model).name, std::string("iso15066"));
}

TEST(SsmLawTest, UnknownModelNameIsRefused) {
  EXPECT_EQ(FindSsmLaw("fancy"), nullptr);
  EXPECT_EQ(FindSsmLaw(""), nullptr);
  EXPECT_EQ(FindSsmLaw("ISO15066"), nullptr);  // names are case-sensitive, as the config's
  Config c;
  EXPECT_THROW(SetConfigKey("test", "ssm.model", "fancy", &c), ConfigError);
  EXPECT_THROW(SsmLawOf(static_cast<SsmModel>(99)), std::logic_error);
}

TEST(SsmLawTest, OnlyModelsThatReadTheStoppingTableAcceptOne) {
  // config validation refuses ssm.stopping_table for a model whose row does not read it
  for (const SsmLawEntry& e : SsmLaws()) {
    const std::vector<std::string> set = {std::string("ssm.model=") + e.name,
                                          "ssm.stopping_table=" HRC_SOURCE_DIR
                                          "/configs/stopping/default.csv"};
    if (e.reads_stopping_table) {
      EXPECT_NO_THROW(LoadConfig("", set)) << e.name;
    } else {
      EXPECT_THROW(LoadConfig("", set), ConfigError) << e.name;
    }
  }
}

TEST(SsmLawTest, EveryRowBuildsTheModelItNames) {
  for (const SsmLawEntry& e : SsmLaws()) {
    SsmConfig c;
    c.model = e.model;
    const std::shared_ptr<const SsmLaw> law = MakeSsmLaw(c, RampStopping(c.t_stop));
    ASSERT_NE(law, nullptr) << e.name;
    // only the model that reads a stopping table depends on the robot's motion today
    EXPECT_EQ(law->speed_dependent(), e.reads_stopping_table) << e.name;
    // every model's nominal S_p with the defaults and the ramp's stop is the constant 0.8425 m
    EXPECT_NEAR(law->ProtectiveDistance(c.v_robot, Payload::kNone), 0.8425, 1e-12) << e.name;
    // and an Ssm of the config holds its law
    EXPECT_EQ(Ssm(c).speed_dependent(), law->speed_dependent()) << e.name;
  }
}

TEST(SsmLawTest, CopiesOfAnSsmShareItsImmutableLaw) {
  SsmConfig c;
  c.model = SsmModel::kIso15066Speed;
  const Ssm a(c);
  const Ssm b = a;  // NOLINT(performance-unnecessary-copy-initialization): the copy is the test
  EXPECT_EQ(&a.law(), &b.law());
  EXPECT_EQ(b.TargetOverride(1.0, {1.0, 0.5, Payload::kNone}),
            a.TargetOverride(1.0, {1.0, 0.5, Payload::kNone}));
}

}  // namespace
}  // namespace hrc
