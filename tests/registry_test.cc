// The policy registry: one list resolves every name (baselines, planners, checkpoints).
#include "hrc/learner/registry.h"

#include <gtest/gtest.h>

#include <set>

#include "hrc/plan/rollout.h"
#include "test_util.h"

namespace hrc {
namespace {

TEST(RegistryTest, ListsBaselinesAndPlannersOnceEach) {
  std::set<std::string> names;
  int baselines = 0, planners = 0;
  for (const RegisteredPolicy& p : PolicyRegistry()) {
    EXPECT_TRUE(names.insert(p.name).second) << p.name;
    EXPECT_GT(std::string(p.doc).size(), 10u) << p.name;
    EXPECT_EQ(FindRegisteredPolicy(p.name), &p);
    (p.kind == PolicyKind::kBaseline ? baselines : planners)++;
    EXPECT_EQ(p.baseline != nullptr, p.kind == PolicyKind::kBaseline) << p.name;
  }
  EXPECT_EQ(baselines, 3);
  EXPECT_EQ(planners, 7);
  EXPECT_EQ(RegisteredPolicyNames(),
            "random, greedy, proactive-rule, rollout, clairvoyant, belief, tree, tree-belief, "
            "tree-untimed, tree-clairvoyant");
  EXPECT_EQ(FindRegisteredPolicy("no-such-policy"), nullptr);
}

TEST(RegistryTest, ResolvesEveryRegisteredNameToAFreshPolicy) {
  const Config config = hrc_test::MakeConfig();
  Config tracked = config;
  tracked.perception.mode = PerceptionMode::kTracked;
  for (const RegisteredPolicy& p : PolicyRegistry()) {
    // a planner on the goal filter's belief needs the filter: refused at once without it
    const bool belief = p.kind == PolicyKind::kPlanner && p.future == RolloutFuture::kBelief;
    if (belief) {
      EXPECT_THROW(ResolvePolicy(p.name, config, "--policy"), ConfigError) << p.name;
    }
    PolicyFactory make = ResolvePolicy(p.name, belief ? tracked : config);
    std::unique_ptr<Policy> a = make(), b = make();
    ASSERT_NE(a, nullptr) << p.name;
    EXPECT_NE(a.get(), b.get()) << p.name;
    EXPECT_EQ(dynamic_cast<RolloutPolicy*>(a.get()) != nullptr, p.kind == PolicyKind::kPlanner);
  }
}

TEST(RegistryTest, ResolvesCheckpointsAndRunFolders) {
  const Config config = hrc_test::MakeConfig();
  for (const std::string& path :
       {std::string(HRC_SOURCE_DIR "/docs/runs/proactive"),
        std::string(HRC_SOURCE_DIR "/docs/runs/proactive/checkpoint.pt")}) {
    std::unique_ptr<Policy> p = ResolvePolicy(path, config)();
    ASSERT_NE(p, nullptr);
    EXPECT_TRUE(p->Value(Observation(ObsDim(PerceptionMode::kOracle), 0.f)).has_value());
  }
  EXPECT_EQ(PolicyLabel(HRC_SOURCE_DIR "/docs/runs/proactive/"), "proactive");
  EXPECT_EQ(PolicyLabel(HRC_SOURCE_DIR "/docs/runs/proactive/checkpoint.pt"), "proactive");
  EXPECT_EQ(PolicyLabel("greedy"), "greedy");
}

TEST(RegistryTest, UnknownNamesAndPlannersAsBaseAreRefusedNamingTheirSource) {
  const Config config = hrc_test::MakeConfig();
  try {
    ResolvePolicy("nope", config, "--policy");
    ADD_FAILURE() << "resolved an unknown name";
  } catch (const PolicyNameError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--policy 'nope': unknown policy (known: random, greedy, proactive-rule, rollout, "
              "clairvoyant, belief, tree, tree-belief, tree-untimed, tree-clairvoyant) and no such "
              "checkpoint or run folder");
  }
  // a planner's base acts alone
  Config nested = hrc_test::MakeConfig({"planner.base=rollout"});
  try {
    ResolvePolicy("rollout", nested);
    ADD_FAILURE() << "a planner over a planner";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'planner.base' is the planner 'rollout'"),
              std::string::npos)
        << e.what();
  }
  // a base that is no policy names planner.base
  Config missing = hrc_test::MakeConfig({"planner.base=/no/such/run"});
  try {
    ResolvePolicy("clairvoyant", missing);
    ADD_FAILURE() << "resolved a missing base";
  } catch (const PolicyNameError& e) {
    EXPECT_NE(std::string(e.what()).find("planner.base '/no/such/run': unknown policy"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hrc
