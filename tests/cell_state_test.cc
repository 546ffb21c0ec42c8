#include "hrc/serve/cell_state.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/env/policy.h"
#include "test_util.h"

namespace hrc {
namespace {

class CellStateTest : public hrc_test::MujocoTest {};

// the palletizing cell and its process under the default numbers
const Cell& Palletizing() { return *DefaultCell(); }
const Process& DefaultProcess() {
  static const Process process{ProcessConfig{}};
  return process;
}

TEST_F(CellStateTest, NamedStateNormalizesToTheTwinsObservation) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  GreedyPolicy greedy;
  int d = 0;  // the decision
  // the first 40 decisions, each checked before it is taken
  auto act = [&](const Env& e, const Observation& obs, const ActionMask& mask) {
    std::vector<double> raw(obs.size());
    std::vector<float> built(obs.size());
    BuildObservation(env.obs_context(), built.data(), raw.data());
    // through JSON text and back: the same floats, bit for bit
    const nlohmann::json state = nlohmann::json::parse(
        CellStateToJson(e.cell(), PerceptionMode::kOracle, raw.data()).dump());
    EXPECT_EQ(ObservationFromCellState(e.twin().process(), PerceptionMode::kOracle, state), obs)
        << "decision " << d;
    ++d;
    return greedy.Act(e, obs, mask);
  };
  RunEpisode(&env, act, 11, [](const EpisodeStep& step) { return step.index + 1 < 40; });
}

TEST_F(CellStateTest, SeedStatesCarryTheHumanWithoutItsTask) {
  const PerceptionMode mode = PerceptionMode::kSeed;
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(),
          hrc_test::MakeConfig({"perception.mode=seed"}));
  GreedyPolicy greedy;
  nlohmann::json state;
  int d = 0;  // the decision
  // the first 20 decisions, each checked before it is taken
  auto act = [&](const Env& e, const Observation& obs, const ActionMask& mask) {
    // the request a controller sends: every field of the layout, nothing perceived
    state = nlohmann::json::parse(ActRequest(e, mask)["state"].dump());
    EXPECT_EQ(state.size(), ObservationTable(mode).size());
    EXPECT_EQ(ObservationFromCellState(e.twin().process(), mode, state), obs) << "decision " << d;
    ++d;
    return greedy.Act(e, obs, mask);
  };
  RunEpisode(&env, act, 11, [](const EpisodeStep& step) { return step.index + 1 < 20; });
  EXPECT_TRUE(state.contains("position"));
  EXPECT_TRUE(state.contains("target_zone"));
  EXPECT_FALSE(state.contains("activity"));
  EXPECT_FALSE(state.contains("task_time_left"));
  state["activity"] = std::vector<double>(kNumHumanTasks, 0.0);
  try {
    ObservationFromCellState(env.twin().process(), mode, state);
    ADD_FAILURE() << "accepted the task";
  } catch (const RequestError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_STREQ(e.what(),
                 "field 'state.activity': unknown (GET /v1/schema lists the fields of layout "
                 "'seed')");
  }
}

TEST_F(CellStateTest, ClippedFieldsClipAndUnclippedOnesAreRefused) {
  std::vector<double> raw(ObsDim(PerceptionMode::kOracle), 0.0);
  nlohmann::json state = CellStateToJson(Palletizing(), PerceptionMode::kOracle, raw.data());
  state["separation"] = {99.0};  // clipped: the table maps it to 1
  Observation obs = ObservationFromCellState(DefaultProcess(), PerceptionMode::kOracle, state);
  int k = 0;
  for (const ObsField& f : ObservationTable(PerceptionMode::kOracle)) {
    if (std::string(f.name) == "separation") {
      EXPECT_EQ(obs[k], 1.0f);
    }
    k += f.size;
  }
  state["feeder_level"] = {13, 0};  // unclipped, range [0, 12]
  try {
    ObservationFromCellState(DefaultProcess(), PerceptionMode::kOracle, state);
    ADD_FAILURE() << "accepted";
  } catch (const RequestError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_STREQ(e.what(), "field 'state.feeder_level[0]' = 13: outside its range [0, 12]");
  }
}

TEST(CellStateMaskTest, MasksAreBooleansOrBitsWithOneValidAction) {
  nlohmann::json m = nlohmann::json::array();
  for (int a = 0; a < kNumActions; ++a) m.push_back(a == kWait ? 1 : 0);
  ActionMask mask = ActionMaskFromJson(m, kNumActions);
  EXPECT_TRUE(mask[kWait]);
  EXPECT_FALSE(mask[kPieceAToBoxL]);
  m[kPieceAToBoxL] = 2;
  EXPECT_THROW(ActionMaskFromJson(m, kNumActions), RequestError);
  m[kPieceAToBoxL] = "yes";
  EXPECT_THROW(ActionMaskFromJson(m, kNumActions), RequestError);
  // a mask of another length than the cell's action table
  m[kPieceAToBoxL] = 0;
  EXPECT_THROW(ActionMaskFromJson(m, kNumActions + 1), RequestError);
}

TEST(CellStateSchemaTest, SchemaFollowsTheTableOfTheMode) {
  for (PerceptionMode mode :
       {PerceptionMode::kOracle, PerceptionMode::kTracked, PerceptionMode::kSeed}) {
    nlohmann::json s = CellStateSchema(Palletizing(), mode);
    EXPECT_EQ(s["layout"], ObservationLayoutName(mode));
    int total = 0, perceived = 0;
    for (const auto& f : s["fields"]) total += f["size"].get<int>();
    for (const auto& f : s.value("perceived", nlohmann::json::array())) {
      perceived += f["size"].get<int>();
      EXPECT_TRUE(f["group"] == kHumanGroup || f["group"] == kIntentGroup) << f["name"];
    }
    EXPECT_EQ(total + perceived, ObsDim(mode));
    EXPECT_EQ(perceived > 0, mode == PerceptionMode::kTracked);
    EXPECT_EQ(s.contains("track"), mode == PerceptionMode::kTracked);
    EXPECT_EQ(s["fields"].size() + s.value("perceived", nlohmann::json::array()).size(),
              ObservationTable(mode).size());
  }
  // seed: the oracle's human fields without the task and the time left
  const nlohmann::json schema = CellStateSchema(Palletizing(), PerceptionMode::kSeed);
  std::set<std::string> seed;
  for (const auto& f : schema["fields"]) seed.insert(f["name"].get<std::string>());
  EXPECT_EQ(seed.count("target_zone"), 1u);
  EXPECT_EQ(seed.count("activity"), 0u);
  EXPECT_EQ(seed.count("task_time_left"), 0u);
}

TEST_F(CellStateTest, TrackedStatesLeaveThePerceivedFieldsToTheServer) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(),
          hrc_test::MakeConfig({"perception.mode=tracked"}));
  ResetResult r = env.Reset(2);
  nlohmann::json state = ActRequest(env, r.action_mask)["state"];
  EXPECT_FALSE(state.contains("measured_position"));
  EXPECT_FALSE(state.contains("zone_posterior"));
  EXPECT_TRUE(state.contains("rail_position"));
  EXPECT_NO_THROW(RawFromCellState(env.cell(), PerceptionMode::kTracked, state));
  EXPECT_THROW(ObservationFromCellState(env.twin().process(), PerceptionMode::kTracked, state),
               std::logic_error);
  state["zone_posterior"] = std::vector<double>(kNumHumanZones, 0.0);
  try {
    RawFromCellState(env.cell(), PerceptionMode::kTracked, state);
    ADD_FAILURE() << "accepted a perceived field";
  } catch (const RequestError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_NE(std::string(e.what()).find("field 'state.zone_posterior': perceived"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(CellStateTest, LineStatesSurviveTheirNames) {
  const Config config = hrc_test::MakeConfig();
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  GreedyPolicy greedy;
  // the first 80 decisions, each checked before it is taken
  auto act = [&](const Env& e, const Observation& obs, const ActionMask& mask) {
    const ProcessState& s = e.twin().state();
    const Process& process = e.twin().process();
    const nlohmann::json named = nlohmann::json::parse(LineToJson(s, process).dump());
    const ProcessState back = LineFromJson(named, process, "line");
    for (int type : {kTypeA, kTypeB}) {
      EXPECT_EQ(Line(back).feeder(type), Line(s).feeder(type));
      EXPECT_EQ(Line(back).crate(type), Line(s).crate(type));
    }
    for (int i : {kLeft, kRight}) {
      EXPECT_EQ(Line(back).present(i), Line(s).present(i));
      EXPECT_EQ(Line(back).fill(i), Line(s).fill(i));
      EXPECT_EQ(Line(back).type(i), Line(s).type(i));
      EXPECT_EQ(Line(back).closed(i), Line(s).closed(i));
    }
    // the same names and values as the act request's line fields
    const nlohmann::json state = ActRequest(e, mask)["state"];
    for (const auto& item : named.items()) EXPECT_EQ(state[item.key()], item.value());
    return greedy.Act(e, obs, mask);
  };
  RunEpisode(&env, act, 4, [](const EpisodeStep& step) { return step.index + 1 < 80; });
  const Process& process = env.twin().process();
  nlohmann::json bad = LineToJson(env.twin().state(), process);
  bad["feeder_level"][0] = 2.5;
  EXPECT_THROW(LineFromJson(bad, process, "line"), RequestError);
  bad = LineToJson(env.twin().state(), process);
  bad["slot_fill"][1] = 0.3;  // not a whole number of pieces
  EXPECT_THROW(LineFromJson(bad, process, "line"), RequestError);
  bad = LineToJson(env.twin().state(), process);
  bad["tcp_position"] = {0, 0, 0};  // not a line field
  EXPECT_THROW(LineFromJson(bad, process, "line"), RequestError);
}

}  // namespace
}  // namespace hrc
