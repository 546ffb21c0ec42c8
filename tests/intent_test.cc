#include "hrc/perception/intent.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "test_util.h"

namespace hrc {
namespace {

constexpr double kDt = 0.02;

const CellLayout& Layout() { return hrc_test::Cell()->layout(); }

struct Fixture {
  Process process{ProcessConfig{}};
  PerceptionConfig config;
  IntentFilter filter{config, HumanConfig{}, process, Layout()};
};

// an exact report of a human at `p` moving with `v`
TrackerView Report(const Point2& p, const Point2& v, bool fresh = true) {
  TrackerView view;
  view.position = p;
  view.velocity = v;
  view.fresh = fresh;
  return view;
}

int Argmax(const ZoneBelief& b) {
  return static_cast<int>(std::max_element(b.begin(), b.end()) - b.begin());
}

double Sum(const ZoneBelief& b) {
  double s = 0;
  for (double v : b) s += v;
  return s;
}

// walks a human in a straight line from `from` to zone `goal` at 1.2 m/s, updating every tick;
// returns the belief in `goal` at each tenth of the way
std::vector<double> WalkTo(const Fixture& f, const ProcessState& line, int from, int goal,
                           IntentState* s) {
  const Point2 a = Layout().zone[from], b = Layout().zone[goal];
  const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
  const Point2 v = {1.2 * (b[0] - a[0]) / len, 1.2 * (b[1] - a[1]) / len};
  const int ticks = static_cast<int>(len / 1.2 / kDt);
  std::vector<double> out;
  for (int i = 1; i <= ticks; ++i) {
    const double u = double(i) / ticks;
    const Point2 p = {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])};
    f.filter.Update(s->t + kDt, line, Report(p, v, i % 5 == 0), s);
    if (i % std::max(1, ticks / 10) == 0) out.push_back(s->belief[goal]);
  }
  return out;
}

// the estimate's leave_s, under leave model `model`, for a human who came from the desk and has
// worked `spent` s at the shelf, with the stays `seen` remembered (line: the initial state)
double LeaveAtShelf(const Fixture& f, LeaveModel model, double spent, const StayRecord& seen) {
  PerceptionConfig config;
  config.intent_leave_model = model;
  const IntentFilter filter(config, HumanConfig{}, f.process, Layout());
  const ProcessState line = f.process.Initial();
  IntentState s;
  filter.Reset(0, line, &s);
  s.standing_zone = kZoneShelf;
  s.left_zone = kZoneDesk;
  s.standing_s = spent;
  s.seen = seen;
  return filter.Estimate(s, Report(Layout().zone[kZoneShelf], {0, 0}), line).leave_s;
}

TEST(IntentTest, PriorFollowsTheLineState) {
  Fixture f;
  ProcessState line = f.process.Initial();
  // full feeders, boxes in both slots, none full: a human leaving slot L starts a new task,
  // and the line calls only for desk work
  ZoneBelief p = f.filter.Prior(line, kZoneSlotL);
  EXPECT_NEAR(Sum(p), 1, 1e-12);
  EXPECT_GT(p[kZoneDesk], 0.99);
  // a low feeder makes restocking (the shelf first) likely
  Line(&line).feeder(kTypeA) = 2;
  p = f.filter.Prior(line, kZoneDesk);
  EXPECT_EQ(Argmax(p), kZoneShelf);
  EXPECT_EQ(p[kZoneDesk], 0);
  // a full open box makes closing its lid likely
  ProcessState full = f.process.Initial();
  Line(&full).fill(kRight) = 6;
  Line(&full).type(kRight) = kTypeB;
  p = f.filter.Prior(full, kZoneDesk);
  EXPECT_EQ(Argmax(p), kZoneSlotR);
  // after the shelf comes a feeder; after the box stack a slot
  p = f.filter.Prior(line, kZoneShelf);
  EXPECT_NEAR(p[kZoneFeederA] + p[kZoneFeederB], 1, 1e-12);
  EXPECT_GT(p[kZoneFeederA], p[kZoneFeederB]);  // feeder A is the low one
  p = f.filter.Prior(line, kZoneBoxStack);
  EXPECT_NEAR(p[kZoneSlotL] + p[kZoneSlotR], 1, 1e-12);
}

TEST(IntentTest, StandingStillBetweenZonesKeepsThePrior) {
  Fixture f;
  ProcessState line = f.process.Initial();
  Line(&line).feeder(kTypeB) = 1;
  IntentState s;
  f.filter.Reset(0, line, &s);
  const ZoneBelief prior = s.belief;
  EXPECT_EQ(prior, f.filter.Prior(line, kZoneDesk));
  // halfway between the desk and the shelf, not moving
  const Point2 a = Layout().zone[kZoneDesk], b = Layout().zone[kZoneShelf];
  const Point2 mid = {0.5 * (a[0] + b[0]) + 0.7, 0.5 * (a[1] + b[1])};
  for (int i = 1; i <= 500; ++i) f.filter.Update(i * kDt, line, Report(mid, {0, 0}), &s);
  for (int z = 0; z < kNumHumanZones; ++z) EXPECT_DOUBLE_EQ(s.belief[z], prior[z]) << z;
  EXPECT_EQ(s.standing_zone, kZoneNone);
}

TEST(IntentTest, WalkingStraightAtAZoneConvergesToIt) {
  Fixture f;
  ProcessState line = f.process.Initial();
  Line(&line).feeder(kTypeA) = 3;
  Line(&line).feeder(kTypeB) = 3;
  // from the shelf to feeder B: the prior splits between the feeders, the heading decides
  for (int goal : {kZoneFeederA, kZoneFeederB}) {
    IntentState s;
    f.filter.Reset(0, line, &s);
    s.left_zone = kZoneShelf;
    s.belief = f.filter.Prior(line, kZoneShelf);
    EXPECT_LT(s.belief[goal], 0.6);
    const std::vector<double> b = WalkTo(f, line, kZoneShelf, goal, &s);
    ASSERT_GE(b.size(), 5u);
    EXPECT_GT(b[b.size() / 2], 0.9) << goal;
    EXPECT_GT(b.back(), 0.97) << goal;
    EXPECT_EQ(Argmax(s.belief), goal);
    // walking: arrival is estimated from the distance left
    const IntentEstimate e = f.filter.Estimate(s, Report(Layout().zone[goal], {1.2, 0}), line);
    EXPECT_LT(e.arrive_s, 0.5);
  }
}

TEST(IntentTest, StandingAtAZoneIsWorkingThereAndLeaveTimeCountsDown) {
  Fixture f;
  ProcessState line = f.process.Initial();
  IntentState s;
  f.filter.Reset(0, line, &s);
  const Point2 desk = Layout().zone[kZoneDesk];
  for (int i = 1; i <= 250; ++i)
    f.filter.Update(i * kDt, line, Report(desk, {0, 0}, i % 5 == 0), &s);
  EXPECT_EQ(s.standing_zone, kZoneDesk);
  EXPECT_GT(s.belief[kZoneDesk], 0.99);
  IntentEstimate e = f.filter.Estimate(s, Report(desk, {0, 0}), line);
  EXPECT_EQ(e.arrive_s, 0);
  // nominal desk work: the midpoint of desk_s (15..45 s); 5 s have passed
  EXPECT_NEAR(e.leave_s, 30 - (5 - kDt), 1e-9);
  // noise in the speed does not end the work: only a position outside the zone's radius does
  f.filter.Update(s.t + kDt, line, Report({desk[0] + 0.05, desk[1]}, {0.5, 0}), &s);
  EXPECT_EQ(s.standing_zone, kZoneDesk);
  // walking away: heading for what follows the desk (a new task), not the desk
  f.filter.Update(s.t + kDt, line, Report({desk[0] - 0.35, desk[1]}, {-1.2, 0}), &s);
  EXPECT_EQ(s.standing_zone, kZoneNone);
  EXPECT_EQ(s.left_zone, kZoneDesk);
  EXPECT_LT(s.belief[kZoneDesk], 1e-3);
}

TEST(IntentTest, ConditionalLeaveTimeIsTheRemainingWorkGivenTheTimeSpent) {
  Fixture f;
  ProcessState line = f.process.Initial();
  // at the shelf only a restock's first leg works (pick_s 3..6 s), then it walks on
  EXPECT_NEAR(f.filter.ExpectedStay(kZoneShelf, kZoneDesk, 1, line), (3 + 6) / 2.0 - 1, 1e-12);
  EXPECT_NEAR(f.filter.ExpectedStay(kZoneShelf, kZoneDesk, 4, line), (4 + 6) / 2.0 - 4, 1e-12);
  EXPECT_EQ(f.filter.ExpectedStay(kZoneShelf, kZoneDesk, 7, line), 0);
  // at the desk (desk_s 15..45 s) with a full line only desk work has weight: the next task is
  // desk work too (30 s on average), counted once
  EXPECT_NEAR(f.filter.ExpectedStay(kZoneDesk, kZoneShelf, 5, line), (15 + 45) / 2.0 - 5 + 30,
              1e-12);
  // a 50 s stay is a second desk task begun ~30 s ago: 20 s spent of 15..45
  EXPECT_NEAR(f.filter.ExpectedStay(kZoneDesk, kZoneShelf, 50, line), (20 + 45) / 2.0 - 20 + 30,
              1e-12);
  // the estimate uses it in the conditional model only
  EXPECT_NEAR(LeaveAtShelf(f, LeaveModel::kConditional, 4, {}), 1, 1e-12);
  EXPECT_NEAR(LeaveAtShelf(f, LeaveModel::kMean, 4, {}), f.filter.MeanWork(kZoneShelf) - 4, 1e-12);
}

TEST(IntentTest, AdaptiveStayPoolsTheOperatorsStaysWithTheNominalModel) {
  Fixture f;
  ProcessState line = f.process.Initial();
  // a slow operator: two stays at the shelf of 10 and 12 s (nominal pick_s 3..6 s, then it
  // walks on; the nominal model counts as intent_adapt_weight = 2 stays)
  StayRecord seen;
  seen.stays[kZoneShelf][0] = 10;
  seen.stays[kZoneShelf][1] = 12;
  seen.count[kZoneShelf] = 2;
  ASSERT_EQ(f.config.intent_adapt_weight, 2);
  // 1 s spent: the nominal stay surely lasts longer (3.5 s left); (2 * 3.5 + 9 + 11) / (2 + 2)
  EXPECT_NEAR(f.filter.AdaptiveStay(kZoneShelf, kZoneDesk, 1, line, seen), 27.0 / 4, 1e-12);
  // 4 s spent: nominal P(W > 4) = 2/3, E[W - 4 | W > 4] = 1; (4/3 * 1 + 6 + 8) / (4/3 + 2)
  EXPECT_NEAR(f.filter.AdaptiveStay(kZoneShelf, kZoneDesk, 4, line, seen),
              (4.0 / 3 + 14) / (4.0 / 3 + 2), 1e-12);
  // 7 s spent: the nominal work is over, the operator's stays say (3 + 5) / 2 more
  EXPECT_NEAR(f.filter.AdaptiveStay(kZoneShelf, kZoneDesk, 7, line, seen), 4, 1e-12);
  // longer than any remembered stay: the nominal model's answer (over)
  EXPECT_EQ(f.filter.AdaptiveStay(kZoneShelf, kZoneDesk, 13, line, seen), 0);
  // no stays seen at the zone: the conditional model
  EXPECT_EQ(f.filter.AdaptiveStay(kZoneDesk, kZoneShelf, 5, line, seen),
            f.filter.ExpectedStay(kZoneDesk, kZoneShelf, 5, line));
  // only the latest kStayMemory stays count: the ring keeps the last eight
  StayRecord many;
  for (int k = 0; k < kStayMemory + 2; ++k) {
    many.stays[kZoneShelf][k % kStayMemory] = k < 2 ? 100 : 10;
    ++many.count[kZoneShelf];
  }
  EXPECT_NEAR(f.filter.AdaptiveStay(kZoneShelf, kZoneDesk, 7, line, many), 3, 1e-12);
  // the estimate uses it in the adaptive model only
  EXPECT_NEAR(LeaveAtShelf(f, LeaveModel::kAdaptive, 7, seen), 4, 1e-12);
  EXPECT_EQ(LeaveAtShelf(f, LeaveModel::kMean, 7, seen), 0);
}

TEST(IntentTest, EveryEndedStayIsRemembered) {
  Fixture f;
  ProcessState line = f.process.Initial();
  Line(&line).feeder(kTypeA) = 3;
  IntentState s;
  f.filter.Reset(0, line, &s);
  // walk from the desk to the shelf, work there 5 s, walk on to feeder A
  WalkTo(f, line, kZoneDesk, kZoneShelf, &s);
  const Point2 shelf = Layout().zone[kZoneShelf];
  for (int i = 0; i < 250; ++i) f.filter.Update(s.t + kDt, line, Report(shelf, {0, 0}), &s);
  ASSERT_EQ(s.standing_zone, kZoneShelf);
  EXPECT_EQ(s.seen.count[kZoneShelf], 0);  // still working: not ended
  const double stay = s.standing_s;
  EXPECT_NEAR(stay, 5, 2 * kDt);
  WalkTo(f, line, kZoneShelf, kZoneFeederA, &s);
  EXPECT_EQ(s.seen.count[kZoneShelf], 1);
  EXPECT_NEAR(s.seen.stays[kZoneShelf][0], stay, kDt);
  // a new episode forgets them
  f.filter.Reset(s.t, line, &s);
  EXPECT_EQ(s.seen.count[kZoneShelf], 0);
}

TEST(IntentTest, SampledHumanWorksWhereTheFilterSeesItWithTheTimeStillAllowed) {
  Fixture f;
  ProcessState line = f.process.Initial();
  IntentState s;
  f.filter.Reset(0, line, &s);
  s.standing_zone = kZoneShelf;
  s.standing_s = 1.0;
  const Range pick = HumanConfig{}.pick_s;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    HumanState h;
    h.rng.Seed(seed);
    f.filter.SampleHuman(s, line, &h);
    // at the shelf only a restock's first leg works: its route goes on to a feeder
    EXPECT_FALSE(h.walking);
    EXPECT_EQ(h.leg, 0);
    EXPECT_EQ(h.target_zone(), kZoneShelf);
    ASSERT_EQ(h.num_legs, 2);
    EXPECT_TRUE(h.legs[1].zone == kZoneFeederA || h.legs[1].zone == kZoneFeederB);
    EXPECT_GE(h.legs[0].work_s, std::max(pick.min, s.standing_s));
    EXPECT_LE(h.legs[0].work_s, pick.max);
    EXPECT_NEAR(h.work_left, h.legs[0].work_s - s.standing_s, 1e-12);
  }
  // past the range's end the work is over
  s.standing_s = pick.max + 5;
  HumanState h;
  h.rng.Seed(3);
  f.filter.SampleHuman(s, line, &h);
  EXPECT_EQ(h.work_left, 0);
}

TEST(IntentTest, SampledWalkFollowsTheBeliefAndTheRouteJustLeft) {
  Fixture f;
  ProcessState line = f.process.Initial();
  IntentState s;
  f.filter.Reset(0, line, &s);
  // walking, the belief all on the left slot, having left the box stack: carrying a box there
  s.belief.fill(0);
  s.belief[kZoneSlotL] = 1;
  s.left_zone = kZoneBoxStack;
  HumanState h;
  h.rng.Seed(9);
  f.filter.SampleHuman(s, line, &h);
  EXPECT_TRUE(h.walking);
  EXPECT_EQ(h.task, kBringBoxL);
  EXPECT_EQ(h.leg, 1);
  EXPECT_EQ(h.target_zone(), kZoneSlotL);
  EXPECT_EQ(h.work_left, h.legs[1].work_s);
  // from the desk: a new task, drawn in proportion to the belief
  s.left_zone = kZoneDesk;
  s.belief.fill(0);
  s.belief[kZoneShelf] = 0.75;
  s.belief[kZoneBoxStack] = 0.25;
  int shelf = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    HumanState g;
    g.rng.Seed(100 + i);
    f.filter.SampleHuman(s, line, &g);
    ASSERT_TRUE(g.target_zone() == kZoneShelf || g.target_zone() == kZoneBoxStack);
    EXPECT_EQ(g.leg, 0);
    shelf += g.target_zone() == kZoneShelf;
  }
  EXPECT_NEAR(double(shelf) / n, 0.75, 0.04);
}

TEST(IntentTest, FilterStateIsAValue) {
  Fixture f;
  ProcessState line = f.process.Initial();
  Line(&line).feeder(kTypeA) = 3;
  IntentState a;
  f.filter.Reset(0, line, &a);
  a.left_zone = kZoneShelf;
  IntentState b = a;
  WalkTo(f, line, kZoneShelf, kZoneFeederA, &a);
  WalkTo(f, line, kZoneShelf, kZoneFeederA, &b);
  EXPECT_EQ(a.belief, b.belief);
}

}  // namespace
}  // namespace hrc
