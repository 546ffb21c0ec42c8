#include "hrc/twin/cell.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "app_runner.h"
#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/learner/registry.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/openapi.h"
#include "hrc/twin/cell_check.h"
#include "hrc/twin/cell_model.h"
#include "test_util.h"

namespace hrc {
namespace {

using hrc_test::ExpectFailure;
using hrc_test::kExitBadInput;
using hrc_test::RunApp;
using hrc_test::Temp;

// the palletizing description with its MJCF named by an absolute path (it is written elsewhere)
std::string Palletizing() {
  std::string text = DefaultCellYaml();
  const std::string rel = "mjcf: ../../mjcf/cell.xml";
  text.replace(text.find(rel), rel.size(),
               std::string("mjcf: ") + HRC_SOURCE_DIR + "/mjcf/cell.xml");
  return text;
}

// `text` with the first `from` replaced by `to` (which must be there)
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("no '" + from + "' in the description");
  return text.replace(at, from.size(), to);
}

// the 1-based line of the first `what` in `text`
int LineOf(const std::string& text, const std::string& what) {
  const size_t at = text.find(what);
  if (at == std::string::npos) throw std::logic_error("no '" + what + "' in the description");
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

// a small order, so that every policy (the tree search too) ends an episode in seconds and the
// completion search sees every line state
const std::string kSmallOrder =
    " --set process.order_crates_a=1 --set process.order_crates_b=0 "
    "--set process.crate_capacity=1 --set process.box_capacity=2 --set process.feeder_capacity=2 "
    "--set process.feeder_initial=2";

// Expects hrc_eval on description `text` to refuse it (exit 2, before any work) naming
// file:line of the first `at` in the text (if not empty) and every word of `words`.
void ExpectRefused(const std::string& name, const std::string& text, const std::string& at,
                   std::vector<std::string> words, const std::string& settings = "") {
  const std::string path = Temp(name + ".yaml", text);
  if (!at.empty()) words.push_back(path + ":" + std::to_string(LineOf(text, at)));
  hrc_test::Outcome o =
      RunApp("hrc_eval --policy greedy --episodes 1 --set env.cell=" + path + settings);
  EXPECT_EQ(o.status, kExitBadInput) << name << "\n" << o.output;
  for (const std::string& w : words) {
    EXPECT_NE(o.output.find(w), std::string::npos) << name << ": no '" << w << "' in\n" << o.output;
  }
  hrc_test::ExpectNoWork(o);
}

TEST(CellTest, ThePalletizingCellIsItsDescription) {
  const Cell& c = *DefaultCell();
  EXPECT_EQ(c.name(), "palletizing");
  EXPECT_EQ(c.num_actions(), 9);
  EXPECT_EQ(c.num_zones(), 7);
  EXPECT_EQ(c.num_tasks(), 7);
  EXPECT_EQ(c.num_tools(), 2);
  EXPECT_EQ(c.ActionName(c.wait_action()), std::string("wait"));
  EXPECT_EQ(c.ActionName(c.tool_change_action()), std::string("tool change"));
  EXPECT_EQ(c.TaskName(c.idle_task()), std::string("desk work"));
  // the file on disk is the embedded text
  EXPECT_EQ(hrc_test::Slurp(std::string(HRC_SOURCE_DIR) + "/configs/cells/palletizing.yaml"),
            DefaultCellYaml());
  // the digest is what the description says, not how: a comment does not change it
  auto commented = Cell::Parse(std::string("# a comment\n") + DefaultCellYaml(), "x.yaml", "");
  EXPECT_EQ(commented->digest(), c.digest());
  auto changed =
      Cell::Parse(Replace(DefaultCellYaml(), "label: desk}", "label: office}"), "x.yaml", "");
  EXPECT_NE(changed->digest(), c.digest());
}

TEST(CellTest, EveryShippedCellPassesItsChecks) {
  for (const char* name : {"palletizing", "kitting"}) {
    const std::string path = std::string(HRC_SOURCE_DIR) + "/configs/cells/" + name + ".yaml";
    auto cell = Cell::Load(path);
    Process process(cell, ProcessConfig{});
    EXPECT_NO_THROW(CheckCell(process)) << name;
    EXPECT_NO_THROW(CellModel::Load(cell->mjcf(), cell)) << name;
  }
}

TEST(CellTest, BadDescriptionsAreRefusedAtLoadNamingFileLineAndName) {
  const std::string base = Palletizing();
  ExpectRefused("unknown_key",
                Replace(base, "  - name: B->L\n    tool:", "  - name: B->L\n    tol:"),
                "tol:", {"unknown key 'tol'", "accepted: name, tool, role"});
  ExpectRefused("effects_at",
                Replace(base, "effects: [feeder_A.level = feeder_capacity]",
                        "effects: [feeder_A.level = feeder_capacity]\n      effects_at: sometimes"),
                "effects_at: sometimes", {"task 'restock A'", "sometimes", "end | start | during"});
  ExpectRefused("duplicate_action", Replace(base, "  - name: B->L\n", "  - name: A->L\n"),
                "  - name: A->L\n    tool: component_gripper\n    variants:\n      - when: "
                "[feeder_B",
                {"action 'A->L' is given twice"});
  ExpectRefused("duplicate_name", Replace(base, "parts: [A, B]", "parts: [A, B, order_a]"),
                "parts: [A, B, order_a]", {"part 'order_a'", "the name is taken", "parameter"});
  ExpectRefused("unknown_station",
                Replace(base, "{station: stack_A, dwell: grasp, payload: crate}",
                        "{station: stack_C, dwell: grasp, payload: crate}"),
                "station: stack_C", {"unknown station 'stack_C'"});
  ExpectRefused("site_not_in_mjcf", Replace(base, "site: robot_pallet_b,", "site: robot_pallet_z,"),
                "site: robot_pallet_z", {"station 'pallet_B'", "site 'robot_pallet_z' is not in"});
  ExpectRefused(
      "tool_nobody_mounts",
      Replace(Replace(base, "  - {name: crate_gripper, geom: tool_crate, rack: rack_tool_crate}",
                      "  - {name: crate_gripper, geom: tool_crate, rack: rack_tool_crate}\n"
                      "  - {name: vacuum, geom: tool_crate}"),
              "  - name: crate out\n    tool: crate_gripper",
              "  - name: crate out\n    tool: vacuum"),
      "  - name: crate out", {"action 'crate out' needs tool 'vacuum'", "no action mounts"});
  ExpectRefused("part_without_source", Replace(base, "parts: [A, B]", "parts: [A, B, C]"),
                "parts: [A, B, C]", {"part 'C' has no source"});
  ExpectRefused("malformed_condition",
                Replace(base, "[crate_A.fill >= crate_capacity, shipped_A < order_a]",
                        "[crate_A.fill >= , shipped_A < order_a]"),
                "crate_A.fill >= ,", {"'crate_A.fill >='", "expected a number or a name"});
  ExpectRefused("unknown_variable",
                Replace(base, "effects: [crate_A.away = 1]", "effects: [crate_Q.away = 1]"),
                "crate_Q.away", {"'crate_Q.away' is not a state variable"});
  ExpectRefused("malformed_yaml", Replace(base, "parts: [A, B]", "parts: [A, B"), "",
                {"malformed YAML"});
  // what the numbers decide: an action that can never be valid, an order that can never
  // complete (a condition no effect can meet, and conditions that never hold together)
  // (both variants of A->L: a box of type A, or an empty one)
  ExpectRefused(
      "never_valid",
      Replace(Replace(base, "[feeder_A.level > 0, box_L.present == 1,",
                      "[feeder_A.level > feeder_capacity, box_L.present == 1,"),
              "[feeder_A.level > 0, box_L.present == 1,",
              "[feeder_A.level > feeder_capacity, box_L.present == 1,"),
      "  - name: A->L",
      {"action 'A->L' can never be valid", "'feeder_A.level > feeder_capacity' never holds",
       "feeder_A.level reaches only [0, 12]"});
  ExpectRefused("order_beyond_reach",
                Replace(base, "complete: [shipped_A >= order_a, shipped_B >= order_b]",
                        "complete: [shipped_A >= order_a + 1, shipped_B >= order_b]"),
                "complete:",
                {"the order can never complete", "'shipped_A >= order_a + 1' never holds",
                 "shipped_A reaches only [0, 2]", "changed by action 'crate out'"});
  ExpectRefused(
      "order_never_together",
      Replace(base, "complete: [shipped_A >= order_a, shipped_B >= order_b]",
              "complete: [shipped_A >= order_a, started_A == 0]"),
      "complete:",
      {"the order can never complete from the initial state", "'started_A == 0'", "line states"},
      kSmallOrder);
  // a parameter of the description that the command line sets, refused when unknown
  const std::string kitting = std::string(HRC_SOURCE_DIR) + "/configs/cells/kitting.yaml";
  ExpectFailure(
      "hrc_eval --policy greedy --episodes 1 --set env.cell=" + kitting + " --set cell.kids=3",
      kExitBadInput, {"cell.kids", "has no parameter 'kids'", "kits"});
  ExpectFailure(
      "hrc_eval --policy greedy --episodes 1 --set env.cell=" + kitting + " --set cell.kits=0",
      kExitBadInput, {"cell.kits=0", "accepts [1, 50]"});
  ExpectFailure("hrc_eval --policy greedy --episodes 1 --set env.cell=/no/such/cell.yaml",
                kExitBadInput, {"/no/such/cell.yaml", "cannot read the cell description"});
}

// the palletizing cell with a 10th action: the robot parks at the crate gripper's rack
std::string WithParkAction() {
  std::string text =
      Replace(Palletizing(),
              "  - {name: rack_crate, site: robot_rack_crate, label: rack (crate gripper)}\n",
              "  - {name: rack_crate, site: robot_rack_crate, label: rack (crate gripper)}\n"
              "  - {name: park, site: robot_rack_crate, label: park}\n");
  return Replace(text, "  - {name: wait, role: wait}\n",
                 "  - {name: wait, role: wait}\n"
                 "  - name: park\n    productive: false\n    variants:\n"
                 "      - visits: [{station: park, dwell: release}]\n");
}

TEST(CellTest, AddingAnActionIsOneRow) {
  const std::string path = Temp("park.yaml", WithParkAction());
  auto cell = Cell::Load(path);
  const Cell& base = *DefaultCell();
  ASSERT_EQ(cell->num_actions(), base.num_actions() + 1);
  EXPECT_EQ(cell->ActionName(cell->num_actions() - 1), std::string("park"));
  // the observation grows by the last action's one-hot entry, the serve schema by one action
  for (PerceptionMode mode :
       {PerceptionMode::kOracle, PerceptionMode::kTracked, PerceptionMode::kSeed}) {
    EXPECT_EQ(ObsDim(*cell, mode), ObsDim(base, mode) + 1);
    EXPECT_EQ(CellStateSchema(*cell, mode)["actions"].size(), size_t(cell->num_actions()));
    const nlohmann::json doc = OpenApiDocument(*cell, mode, "test", 1 << 20, false);
    EXPECT_EQ(doc["components"]["schemas"]["ActionMask"]["maxItems"], cell->num_actions());
  }
  // the environment's mask has the new action, valid at every decision
  Config config = hrc_test::MakeConfig({"env.cell=" + path});
  auto model = CellModel::ForConfig(config.env);
  Env env(model, std::make_shared<const Planner>(model, config.robot), config);
  ResetResult r = env.Reset(7);
  EXPECT_EQ(env.num_actions(), cell->num_actions());
  EXPECT_EQ(static_cast<int>(r.obs.size()), env.obs_dim());
  EXPECT_TRUE(r.action_mask[cell->num_actions() - 1]);
  StepResult s = env.Step(cell->num_actions() - 1);
  EXPECT_GT(s.info.duration_s, 0);  // the robot went to its park pose and back
  EXPECT_FALSE(s.terminated);
  // every policy of the registry ends an episode on it
  for (const RegisteredPolicy& entry : PolicyRegistry()) {
    const std::string policy = entry.name;
    const bool belief =
        policy.find("belief") != std::string::npos || policy.find("untimed") != std::string::npos;
    hrc_test::Outcome o =
        RunApp("hrc_eval --policy " + policy + " --episodes 1 --set env.cell=" + path +
               kSmallOrder + (belief ? " --set perception.mode=tracked" : ""));
    EXPECT_EQ(o.status, 0) << policy << "\n" << o.output;
    EXPECT_NE(o.output.find("| 100% |"), std::string::npos) << policy << "\n" << o.output;
  }
}

TEST(CellTest, APolicyIsRefusedOnACellItWasNotTrainedFor) {
  const std::string run = hrc_test::FreshFolder("pallet_run");
  hrc_test::Outcome t =
      RunApp("hrc_train --out " + run + hrc_test::kTinyRun + " --set learner.total_steps=64");
  ASSERT_EQ(t.status, 0) << t.output;
  const std::string kitting = std::string(HRC_SOURCE_DIR) + "/configs/cells/kitting.yaml";
  ExpectFailure("hrc_eval --policy " + run + " --episodes 1 --set env.cell=" + kitting,
                kExitBadInput, {"trained on cell 'palletizing'", "this run's cell is 'kitting'"});
  // and a policy trained on the kitting cell is refused on the palletizing one
  const std::string kit_run = hrc_test::FreshFolder("kit_run");
  t = RunApp("hrc_train --out " + kit_run + hrc_test::kTinyRun +
             " --set learner.total_steps=64 --set env.cell=" + kitting);
  ASSERT_EQ(t.status, 0) << t.output;
  ExpectFailure("hrc_eval --policy " + kit_run + " --episodes 1", kExitBadInput,
                {"trained on cell 'kitting'", "this run's cell is 'palletizing'"});
  EXPECT_EQ(
      RunApp("hrc_eval --policy " + kit_run + " --episodes 1 --set env.cell=" + kitting).status, 0);
  // a committed checkpoint of a revision before cell descriptions loads on the palletizing cell
  EXPECT_EQ(
      RunApp(std::string("hrc_eval --episodes 1 --policy ") + HRC_SOURCE_DIR + "/docs/runs/greedy")
          .status,
      0);
}

TEST(CellTest, TheKittingCellIsARealSchedulingProblem) {
  const std::string kitting = std::string(HRC_SOURCE_DIR) + "/configs/cells/kitting.yaml";
  Config config = hrc_test::MakeConfig({"env.cell=" + kitting});
  auto model = CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const Planner>(model, config.robot);
  Env env(model, planner, config);
  EXPECT_EQ(env.cell().name(), "kitting");
  EXPECT_EQ(env.cell().tool_change_action(), -1);  // one gripper
  // greedy halts several times per order; the proactive rule trades halts for time
  double greedy_halts = 0, rule_halts = 0, greedy_min = 0, rule_min = 0;
  const int episodes = 6;
  for (int i = 0; i < episodes; ++i) {
    GreedyPolicy greedy;
    ProactiveRulePolicy rule;
    const EpisodeRun g = RunEpisode(&env, &greedy, 1000 + i);
    const EpisodeRun r = RunEpisode(&env, &rule, 1000 + i);
    ASSERT_TRUE(g.stats.success && r.stats.success);
    greedy_halts += g.stats.halts;
    rule_halts += r.stats.halts;
    greedy_min += g.stats.sim_s / 60;
    rule_min += r.stats.sim_s / 60;
  }
  EXPECT_GE(greedy_halts / episodes, 5);
  EXPECT_LT(rule_halts, greedy_halts / 3);
  EXPECT_GT(rule_min, greedy_min);
}

TEST(CellTest, TheKittingBaselineHoldsAndNamesItsCell) {
  const std::string kitting = std::string(HRC_SOURCE_DIR) + "/configs/cells/kitting.yaml";
  const std::string baseline = std::string(HRC_SOURCE_DIR) + "/tests/regression/kitting.yaml";
  hrc_test::Outcome o = RunApp("hrc_eval --baseline " + baseline + " --set env.cell=" + kitting);
  EXPECT_EQ(o.status, 0) << o.output;
  // on another cell the check refuses to compare
  ExpectFailure("hrc_eval --baseline " + baseline, kExitBadInput,
                {"a baseline of cell 'kitting'", "this run's cell is 'palletizing'"});
}

}  // namespace
}  // namespace hrc
