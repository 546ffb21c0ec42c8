#include "hrc/twin/process.h"

#include <gtest/gtest.h>

#include "palletizing.h"

namespace hrc {
namespace {

class ProcessTest : public ::testing::Test {
 protected:
  // Applies the effects of visits [first, last) of the variant of `action` that runs now (the
  // robot doing that part of the action).
  void Visits(int action, int first, int last) {
    const int variant = process_.Variant(s_, action);
    for (int visit = first; visit < last; ++visit) {
      process_.ApplyVisit(&s_, action, variant, visit);
    }
  }
  // Applies every visit's effects of `action` (the robot doing the whole action).
  void Run(int action) {
    const int variant = process_.Variant(s_, action);
    Visits(action, 0, static_cast<int>(cell().action(action).variants[variant].visits.size()));
  }
  // Applies the effects of human task `task` (as the human does when its last leg ends).
  void Task(int task) { process_.Apply(process_.Bind(cell().tasks()[task].effects), &s_); }
  // The piece action of part type `type` into the box in slot `side`.
  static int PieceAction(int side, int type) {
    if (type == kTypeA) return side == kLeft ? kPieceAToBoxL : kPieceAToBoxR;
    return side == kLeft ? kPieceBToBoxL : kPieceBToBoxR;
  }
  const Cell& cell() const { return process_.cell(); }
  const char* ActionName(int a) const { return cell().ActionName(a); }

  Process process_{ProcessConfig{}};
  ProcessState s_ = process_.Initial();
};

TEST_F(ProcessTest, InitialMaskAllowsPiecesToEmptyBoxesOnly) {
  ActionMask m = process_.Mask(s_);
  for (int a : {kPieceAToBoxL, kPieceAToBoxR, kPieceBToBoxL, kPieceBToBoxR, kToolChange, kWait}) {
    EXPECT_TRUE(m[a]) << ActionName(a);
  }
  for (int a : {kBoxLToCrate, kBoxRToCrate, kCrateOut}) EXPECT_FALSE(m[a]) << ActionName(a);
}

TEST_F(ProcessTest, RemainingWorkCountsDownToNothing) {
  // default order: 2 + 2 crates of 4 boxes of 6 pieces
  // (WorkLeft::left in kRewardKeys order: pieces, boxes, crates)
  WorkLeft left = process_.Remaining(s_);
  EXPECT_EQ(left.left[0], 96);
  EXPECT_EQ(left.left[1], 16);
  EXPECT_EQ(left.left[2], 4);
  Line(&s_).placed(kTypeA) = 30;
  Line(&s_).placed(kTypeB) = 6;
  Line(&s_).delivered() = 5;
  Line(&s_).shipped(kTypeA) = 1;
  Line(&s_).shipped(kTypeB) = 0;
  left = process_.Remaining(s_);
  EXPECT_EQ(left.left[0], 60);
  EXPECT_EQ(left.left[1], 11);
  EXPECT_EQ(left.left[2], 3);
  Line(&s_).placed(kTypeA) = 48;
  Line(&s_).placed(kTypeB) = 48;
  Line(&s_).delivered() = 16;
  Line(&s_).shipped(kTypeA) = 2;
  Line(&s_).shipped(kTypeB) = 2;
  left = process_.Remaining(s_);
  EXPECT_EQ(left.left[0] + left.left[1] + left.left[2], 0);
}

TEST_F(ProcessTest, SingleTypeConstraint) {
  Run(PieceAction(kLeft, kTypeA));
  ActionMask m = process_.Mask(s_);
  EXPECT_TRUE(m[kPieceAToBoxL]);
  EXPECT_FALSE(m[kPieceBToBoxL]);  // box L is type A now
  EXPECT_TRUE(m[kPieceBToBoxR]);
  EXPECT_EQ(Line(s_).type(kLeft), kTypeA);
}

TEST_F(ProcessTest, BoxCapacity) {
  for (int i = 0; i < 6; ++i) Run(PieceAction(kLeft, kTypeB));
  EXPECT_FALSE(process_.Mask(s_)[kPieceBToBoxL]);
  EXPECT_EQ(Line(s_).fill(kLeft), 6);
}

TEST_F(ProcessTest, BoxGoesToCrateOnlyWhenClosed) {
  for (int i = 0; i < 6; ++i) Run(PieceAction(kRight, kTypeA));
  Line(&s_).tool() = kCrateGripper;
  EXPECT_FALSE(process_.Mask(s_)[kBoxRToCrate]);  // full but open
  Task(kCloseLidR);
  EXPECT_TRUE(process_.Mask(s_)[kBoxRToCrate]);
}

TEST_F(ProcessTest, CloseLidNeedsFullBox) {
  Run(PieceAction(kLeft, kTypeA));
  Task(kCloseLidL);
  EXPECT_FALSE(Line(s_).closed(kLeft));
}

TEST_F(ProcessTest, HomogeneityConstraint) {
  for (int i = 0; i < 6; ++i) Run(PieceAction(kLeft, kTypeB));
  Task(kCloseLidL);
  Line(&s_).tool() = kCrateGripper;
  Line(&s_).crate(kTypeA) = 0;
  Line(&s_).crate(kTypeB) = 4;  // crate B full: a type-B box cannot go to crate A instead
  EXPECT_FALSE(process_.Mask(s_)[kBoxLToCrate]);
  Line(&s_).crate(kTypeB) = 3;
  EXPECT_TRUE(process_.Mask(s_)[kBoxLToCrate]);
  Run(kBoxLToCrate);  // picks the box, places it in its type's crate
  EXPECT_EQ(Line(s_).crate(kTypeB), 4);
  EXPECT_EQ(Line(s_).crate(kTypeA), 0);
  EXPECT_EQ(Line(s_).present(kLeft), 0);
}

TEST_F(ProcessTest, CrateLeavesOnlyWhenFull) {
  Line(&s_).tool() = kCrateGripper;
  Line(&s_).crate(kTypeA) = 3;
  EXPECT_FALSE(process_.Mask(s_)[kCrateOut]);
  Line(&s_).crate(kTypeA) = 4;
  EXPECT_TRUE(process_.Mask(s_)[kCrateOut]);
  // the crate that ships is crate A: the variant that runs picks it up first
  const int variant = process_.Variant(s_, kCrateOut);
  const VisitDef& pick = cell().action(kCrateOut).variants[variant].visits[0];
  EXPECT_EQ(cell().stations()[pick.station].name, "crate_A");
  Run(kCrateOut);
  EXPECT_EQ(Line(s_).crate(kTypeA), 0);  // an empty crate took its place
  EXPECT_EQ(Line(s_).shipped(kTypeA), 1);
  EXPECT_EQ(Line(s_).shipped(kTypeB), 0);
  EXPECT_EQ(s_.v[palletizing::Fluent("crate_A.away")], 0);
}

TEST_F(ProcessTest, SlotStaysEmptyUntilHumanBringsBox) {
  // the box leaves the slot with the pick of L->crate (its first visit)
  Visits(kBoxLToCrate, 0, 1);
  EXPECT_EQ(Line(s_).present(kLeft), 0);
  ActionMask m = process_.Mask(s_);
  EXPECT_FALSE(m[kPieceAToBoxL]);
  EXPECT_FALSE(m[kPieceBToBoxL]);
  Task(kBringBoxL);
  EXPECT_TRUE(process_.Mask(s_)[kPieceAToBoxL]);
  EXPECT_EQ(Line(s_).present(kLeft), 1);
  EXPECT_EQ(Line(s_).fill(kLeft), 0);
  EXPECT_EQ(Line(s_).type(kLeft), kTypeNone);
}

TEST_F(ProcessTest, FeederCapacityAndEmptyFeeder) {
  Line(&s_).feeder(kTypeA) = 1;
  Visits(kPieceAToBoxL, 0, 1);  // the pick at feeder A
  EXPECT_EQ(Line(s_).feeder(kTypeA), 0);
  EXPECT_FALSE(process_.Mask(s_)[kPieceAToBoxL]);
  EXPECT_FALSE(process_.Mask(s_)[kPieceAToBoxR]);
  Task(kRestockA);
  EXPECT_EQ(Line(s_).feeder(kTypeA), 12);
}

TEST_F(ProcessTest, MountedToolGatesActions) {
  EXPECT_FALSE(process_.Valid(s_, kPieceAToBoxL, kCrateGripper));
  EXPECT_TRUE(process_.Valid(s_, kPieceAToBoxL, kComponentGripper));
  Line(&s_).crate(kTypeB) = 4;
  EXPECT_FALSE(process_.Valid(s_, kCrateOut, kComponentGripper));
  EXPECT_TRUE(process_.Valid(s_, kCrateOut, kCrateGripper));
}

TEST_F(ProcessTest, WaitAndToolChangeAlwaysValid) {
  Line(&s_).feeder(kTypeA) = 0;
  Line(&s_).feeder(kTypeB) = 0;
  Line(&s_).tool() = kCrateGripper;
  ActionMask m = process_.Mask(s_);
  EXPECT_TRUE(m[kWait]);
  EXPECT_TRUE(m[kToolChange]);
  EXPECT_FALSE(process_.AnyProductive(s_, kCrateGripper));
}

TEST_F(ProcessTest, OrderLimitsNewBoxesPerType) {
  // the order needs 8 boxes of A: the 9th cannot start
  Line(&s_).started(kTypeA) = 8;
  ActionMask m = process_.Mask(s_);
  EXPECT_FALSE(m[kPieceAToBoxL]);
  EXPECT_TRUE(m[kPieceBToBoxL]);
  // but a started box of A is finished
  Line(&s_).type(kLeft) = kTypeA;
  Line(&s_).fill(kLeft) = 3;
  EXPECT_TRUE(process_.Mask(s_)[kPieceAToBoxL]);
}

TEST_F(ProcessTest, OrderCompleteAndProgress) {
  EXPECT_DOUBLE_EQ(process_.Progress(s_), 0);
  Line(&s_).shipped(kTypeA) = 2;
  Line(&s_).shipped(kTypeB) = 2;
  Line(&s_).delivered() = 16;
  EXPECT_TRUE(process_.OrderComplete(s_));
  EXPECT_DOUBLE_EQ(process_.Progress(s_), 1);
}

}  // namespace
}  // namespace hrc
