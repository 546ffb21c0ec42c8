#include "hrc/twin/human.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace hrc {
namespace {

const CellLayout& Layout() { return hrc_test::Cell()->layout(); }

TEST(HumanTest, StartsAtDeskWithOnlyDeskWorkPossible) {
  // at the start feeders are full, no box is full and both slots hold boxes: only desk work
  Process process{ProcessConfig{}};
  ProcessState s = process.Initial();
  Human fsm(HumanConfig{}, process, Layout());
  HumanState h;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    fsm.Reset(s, seed, &h);
    EXPECT_EQ(h.task, kDeskWork);
    EXPECT_EQ(h.target_zone(), kZoneDesk);
    EXPECT_EQ(h.position, Layout().zone[kZoneDesk]);
  }
}

TEST(HumanTest, LineStateRaisesTaskWeights) {
  Process process{ProcessConfig{}};
  HumanConfig config;
  config.weight_desk = {0.01, 0.01};
  Human fsm(config, process, Layout());
  ProcessState empty_slot = process.Initial();
  // the robot picked the box of slot R (the first visit of R->crate)
  process.ApplyVisit(&empty_slot, kBoxRToCrate, 0, 0);
  ASSERT_EQ(Line(empty_slot).present(kRight), 0);
  ProcessState full_box = process.Initial();
  // six pieces of A placed into box L (the place, visit 1 of A->L; the feeder stays full)
  for (int i = 0; i < 6; ++i) {
    process.ApplyVisit(&full_box, kPieceAToBoxL, process.Variant(full_box, kPieceAToBoxL), 1);
  }
  ASSERT_EQ(Line(full_box).fill(kLeft), 6);
  int bring = 0, close = 0;
  HumanState h;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    fsm.Reset(empty_slot, seed, &h);
    bring += h.task == kBringBoxR;
    fsm.Reset(full_box, seed + 1000, &h);
    close += h.task == kCloseLidL;
    // tasks that the state does not call for are never drawn
    fsm.Reset(process.Initial(), seed + 2000, &h);
    EXPECT_EQ(h.task, kDeskWork);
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
  Human fsm(config, process, Layout());
  ProcessState s = process.Initial();
  Line(&s).feeder(kTypeA) = 0;
  HumanState h;
  fsm.Reset(s, 1, &h);
  double max_speed = 0;
  bool restocked = false;
  for (int i = 0; i < 20000 && !restocked; ++i) {
    fsm.Step(0.02, &s, &h);
    max_speed = std::max(max_speed, std::hypot(h.velocity[0], h.velocity[1]));
    restocked = Line(s).feeder(kTypeA) == 12;
  }
  EXPECT_TRUE(restocked);
  EXPECT_NEAR(max_speed, 1.2, 1e-9);
}

TEST(HumanTest, SameSeedSameTrajectoryAndStateIsAValue) {
  Process process{ProcessConfig{}};
  Human fsm(HumanConfig{}, process, Layout());
  ProcessState sa = process.Initial();
  Line(&sa).feeder(kTypeA) = 2;
  Line(&sa).feeder(kTypeB) = 3;
  ProcessState sb = sa;
  HumanState a, b;
  fsm.Reset(sa, 9, &a);
  fsm.Reset(sb, 9, &b);
  for (int i = 0; i < 5000; ++i) {
    fsm.Step(0.02, &sa, &a);
    fsm.Step(0.02, &sb, &b);
    ASSERT_EQ(a.position, b.position);
    ASSERT_EQ(a.task, b.task);
  }
  // a copy of the state (its random stream included) has the same future
  HumanState c = a;
  ProcessState sc = sa;
  for (int i = 0; i < 5000; ++i) {
    fsm.Step(0.02, &sa, &a);
    fsm.Step(0.02, &sc, &c);
    ASSERT_EQ(a.position, c.position);
    ASSERT_EQ(a.task, c.task);
  }
}

TEST(HumanTest, KeyedTaskStreamsShareEachTasksDraws) {
  // two forks with the same key whose streams were used differently before: from the next task
  // on they draw the same numbers (the planner's common random numbers)
  Process process{ProcessConfig{}};
  Human fsm(HumanConfig{}, process, Layout());
  ProcessState s = process.Initial();
  HumanState a, b;
  fsm.Reset(s, 3, &a);
  fsm.Reset(s, 4, &b);
  for (int i = 0; i < 7; ++i) b.rng.Next();
  fsm.KeyTaskStreams(99, &a);
  fsm.KeyTaskStreams(99, &b);
  ProcessState sa = s, sb = s;
  auto next_task = [&](HumanState* h, ProcessState* st) {
    const long started = h->tasks_started;
    while (h->tasks_started == started) fsm.Step(0.02, st, h);
  };
  for (int k = 0; k < 5; ++k) {
    next_task(&a, &sa);
    next_task(&b, &sb);
    EXPECT_EQ(a.task, b.task) << "task " << k;
    EXPECT_EQ(a.speed, b.speed) << "task " << k;
    EXPECT_EQ(a.legs[0].work_s, b.legs[0].work_s) << "task " << k;
  }
  // another key draws other numbers; an unkeyed stream is what it was
  HumanState c;
  fsm.Reset(s, 3, &c);
  fsm.KeyTaskStreams(100, &c);
  ProcessState sc = s;
  next_task(&c, &sc);
  HumanState d, e;
  fsm.Reset(s, 3, &d);
  fsm.Reset(s, 3, &e);
  ProcessState sd = s, se = s;
  next_task(&d, &sd);
  next_task(&e, &se);
  EXPECT_EQ(d.speed, e.speed);
  EXPECT_EQ(d.task_key, 0u);
  HumanState a1;
  fsm.Reset(s, 3, &a1);
  fsm.KeyTaskStreams(99, &a1);
  ProcessState s1 = s;
  next_task(&a1, &s1);
  EXPECT_NE(c.speed, a1.speed);
}

TEST(HumanTest, RouteAndTimeLeft) {
  Process process{ProcessConfig{}};
  HumanConfig config;
  config.desk_s = {0.1, 0.1};
  config.weight_desk = {0.001, 0.001};
  Human fsm(config, process, Layout());
  ProcessState s = process.Initial();
  Line(&s).feeder(kTypeA) = 0;
  Line(&s).feeder(kTypeB) = 12;
  HumanState h;
  fsm.Reset(s, 2, &h);
  while (h.task != kRestockA) fsm.Step(0.02, &s, &h);
  int zones[kMaxLegs];
  ASSERT_EQ(h.RemainingRoute(zones), 2);
  EXPECT_EQ(zones[0], kZoneShelf);
  EXPECT_EQ(zones[1], kZoneFeederA);
  EXPECT_GT(fsm.TaskTimeLeft(h), 6.0);  // at least pick + load
}

TEST(HumanTest, TaskTableRoutesEndWhereTheEffectHappens) {
  // each task's last leg is at the station its effect changes
  const Cell& cell = *DefaultCell();
  const auto& table = cell.tasks();
  EXPECT_EQ(table[kRestockB].legs[1].zone, kZoneFeederB);
  EXPECT_EQ(table[kCloseLidR].legs[0].zone, kZoneSlotR);
  EXPECT_EQ(table[kBringBoxL].legs[1].zone, kZoneSlotL);
  Process process{ProcessConfig{}};
  Human fsm(HumanConfig{}, process, Layout());
  ASSERT_EQ(fsm.num_tasks(), kNumHumanTasks);
  for (int t = 0; t < kNumHumanTasks; ++t) {
    EXPECT_GE(table[t].legs.size(), 1u);
    EXPECT_LE(table[t].legs.size(), 2u);
    EXPECT_EQ(cell.TaskName(t), table[t].name);
    EXPECT_EQ(fsm.LastZone(t), table[t].legs.back().zone);
  }
}

// the palletizing description with `effects_at: TIMING` on the task whose effects line is
// `effects`
std::shared_ptr<const Cell> WithTiming(const std::string& effects, const std::string& timing) {
  std::string text = DefaultCellYaml();
  const size_t at = text.find(effects);
  if (at == std::string::npos) throw std::logic_error("no '" + effects + "'");
  text.insert(at + effects.size(), "\n      effects_at: " + timing);
  return Cell::Parse(text, "timing.yaml", "");
}

// a human who only restocks feeder A (its other tasks are not called for or weigh ~0) on
// `cell`: walks at 1 m/s, picks for 2 s at the shelf and loads the empty feeder A for 6 s; the
// constructor leaves it at the start of the load
struct RestockA {
  static HumanConfig Config() {
    HumanConfig c;
    c.walk_speed = {1, 1};
    c.pick_s = {2, 2};
    c.load_s = {6, 6};
    c.weight_desk = {1e-9, 1e-9};
    return c;
  }
  explicit RestockA(std::shared_ptr<const Cell> cell)
      : process(std::move(cell), ProcessConfig{}, Config()), fsm(Config(), process, Layout()) {
    s = process.Initial();
    Line(&s).feeder(kTypeA) = 0;
    fsm.Reset(s, 3, &h);
    EXPECT_EQ(h.task, kRestockA);
    // walk to the shelf, pick, walk to feeder A: nothing changes the line before the load
    while (h.leg == 0 || h.walking) {
      fsm.Step(0.01, &s, &h);
      EXPECT_EQ(Line(s).feeder(kTypeA), 0);
    }
  }
  Process process;
  Human fsm;
  ProcessState s;
  HumanState h;
};

TEST(HumanTest, EffectsDuringTheWorkRaiseTheFeederPartByPart) {
  RestockA r(WithTiming("effects: [feeder_A.level = feeder_capacity]", "during"));
  ProcessState& s = r.s;
  HumanState& h = r.h;
  // 12 pieces over 6 s: the k-th once k/12 of the work is done, one every 0.5 s
  ASSERT_NEAR(h.work_left, 6, 0.011);
  r.fsm.Step(h.work_left - 3.1, &s, &h);  // 2.9 s of the load done: 5.8 steps due
  EXPECT_EQ(Line(s).feeder(kTypeA), 5);
  r.fsm.Step(0.1, &s, &h);  // mid-load: 6
  EXPECT_EQ(Line(s).feeder(kTypeA), 6);
  // the robot takes a piece meanwhile: the operator loads the pieces he carried, no more
  Line(&s).feeder(kTypeA) -= 1;
  r.fsm.Step(2.0, &s, &h);  // 5 s done: 10 steps, one piece taken
  EXPECT_EQ(Line(s).feeder(kTypeA), 9);
  r.fsm.Step(1.5, &s, &h);  // the load ends within this step: all 12 steps, the next task starts
  EXPECT_EQ(Line(s).feeder(kTypeA), 11);
  EXPECT_EQ(h.num_during, 0);
}

TEST(HumanTest, EffectsAtTheEndChangeNothingWhileLoading) {
  // the default (and the palletizing cell's): the whole restock when the load ends
  RestockA r(Cell::Parse(DefaultCellYaml(), "default.yaml", ""));
  r.fsm.Step(r.h.work_left - 0.01, &r.s, &r.h);
  EXPECT_EQ(Line(r.s).feeder(kTypeA), 0);
  r.fsm.Step(0.02, &r.s, &r.h);
  EXPECT_EQ(Line(r.s).feeder(kTypeA), 12);
}

TEST(HumanTest, EffectsAtTheStartHappenOnArrival) {
  // a box is present as soon as the operator puts it down at the slot, before aligning it
  HumanConfig config;
  config.walk_speed = {1, 1};
  config.pick_s = {2, 2};
  config.place_box_s = {4, 4};
  config.weight_desk = {1e-9, 1e-9};
  Process process(WithTiming("effects: [{when: [box_L.present == 0], do: [box_L.present = 1, "
                             "box_L.fill = 0, box_L.type = none, box_L.closed = 0]}]",
                             "start"),
                  ProcessConfig{}, config);
  Human fsm(config, process, Layout());
  ProcessState s = process.Initial();
  process.ApplyVisit(&s, kBoxLToCrate, 0, 0);  // the robot took the box of slot L
  ASSERT_EQ(Line(s).present(kLeft), 0);
  HumanState h;
  fsm.Reset(s, 5, &h);
  ASSERT_EQ(h.task, kBringBoxL);
  while (h.leg == 0 || h.walking) {
    ASSERT_EQ(Line(s).present(kLeft), 0);
    fsm.Step(0.01, &s, &h);
  }
  EXPECT_EQ(Line(s).present(kLeft), 1);  // on arrival at slot L
  EXPECT_GT(h.work_left, 3.9);
}

}  // namespace
}  // namespace hrc
