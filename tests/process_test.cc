#include "hrc/twin/process.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

class ProcessTest : public ::testing::Test {
 protected:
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
  WorkLeft left = process_.Remaining(s_);
  EXPECT_EQ(left.pieces, 96);
  EXPECT_EQ(left.boxes, 16);
  EXPECT_EQ(left.crates, 4);
  s_.pieces_placed = {30, 6};
  s_.boxes_delivered = 5;
  s_.shipped = {1, 0};
  left = process_.Remaining(s_);
  EXPECT_EQ(left.pieces, 60);
  EXPECT_EQ(left.boxes, 11);
  EXPECT_EQ(left.crates, 3);
  s_.pieces_placed = {48, 48};
  s_.boxes_delivered = 16;
  s_.shipped = {2, 2};
  left = process_.Remaining(s_);
  EXPECT_EQ(left.pieces + left.boxes + left.crates, 0);
}

TEST_F(ProcessTest, SingleTypeConstraint) {
  process_.PlacePiece(&s_, kLeft, kTypeA);
  ActionMask m = process_.Mask(s_);
  EXPECT_TRUE(m[kPieceAToBoxL]);
  EXPECT_FALSE(m[kPieceBToBoxL]);  // box L is type A now
  EXPECT_TRUE(m[kPieceBToBoxR]);
  EXPECT_EQ(s_.slot[kLeft].type, kTypeA);
}

TEST_F(ProcessTest, BoxCapacity) {
  for (int i = 0; i < 6; ++i) process_.PlacePiece(&s_, kLeft, kTypeB);
  EXPECT_FALSE(process_.Mask(s_)[kPieceBToBoxL]);
  EXPECT_EQ(s_.slot[kLeft].fill, 6);
}

TEST_F(ProcessTest, BoxGoesToCrateOnlyWhenClosed) {
  s_.tool = kCrateGripper;
  for (int i = 0; i < 6; ++i) process_.PlacePiece(&s_, kRight, kTypeA);
  EXPECT_FALSE(process_.Mask(s_)[kBoxRToCrate]);  // full but open
  process_.CloseLid(&s_, kRight);
  EXPECT_TRUE(process_.Mask(s_)[kBoxRToCrate]);
}

TEST_F(ProcessTest, CloseLidNeedsFullBox) {
  process_.PlacePiece(&s_, kLeft, kTypeA);
  process_.CloseLid(&s_, kLeft);
  EXPECT_FALSE(s_.slot[kLeft].closed);
}

TEST_F(ProcessTest, HomogeneityConstraint) {
  s_.tool = kCrateGripper;
  for (int i = 0; i < 6; ++i) process_.PlacePiece(&s_, kLeft, kTypeB);
  process_.CloseLid(&s_, kLeft);
  s_.crate[kTypeA] = 0;
  s_.crate[kTypeB] = 4;  // crate B full: a type-B box cannot go to crate A instead
  EXPECT_FALSE(process_.Mask(s_)[kBoxLToCrate]);
  s_.crate[kTypeB] = 3;
  EXPECT_TRUE(process_.Mask(s_)[kBoxLToCrate]);
  process_.PickBox(&s_, kLeft);
  process_.PlaceBoxInCrate(&s_, kTypeB);
  EXPECT_EQ(s_.crate[kTypeB], 4);
  EXPECT_EQ(s_.crate[kTypeA], 0);
}

TEST_F(ProcessTest, CrateLeavesOnlyWhenFull) {
  s_.tool = kCrateGripper;
  s_.crate[kTypeA] = 3;
  EXPECT_FALSE(process_.Mask(s_)[kCrateOut]);
  s_.crate[kTypeA] = 4;
  EXPECT_TRUE(process_.Mask(s_)[kCrateOut]);
  EXPECT_EQ(process_.CrateToShip(s_), kTypeA);
  process_.ShipCrate(&s_, kTypeA);
  EXPECT_EQ(s_.crate[kTypeA], 0);  // an empty crate took its place
  EXPECT_EQ(s_.shipped[kTypeA], 1);
}

TEST_F(ProcessTest, SlotStaysEmptyUntilHumanBringsBox) {
  process_.PickBox(&s_, kLeft);
  ActionMask m = process_.Mask(s_);
  EXPECT_FALSE(m[kPieceAToBoxL]);
  EXPECT_FALSE(m[kPieceBToBoxL]);
  process_.BringEmptyBox(&s_, kLeft);
  EXPECT_TRUE(process_.Mask(s_)[kPieceAToBoxL]);
  EXPECT_EQ(s_.slot[kLeft].fill, 0);
  EXPECT_EQ(s_.slot[kLeft].type, kTypeNone);
}

TEST_F(ProcessTest, FeederCapacityAndEmptyFeeder) {
  s_.feeder[kTypeA] = 1;
  process_.PickPiece(&s_, kTypeA);
  EXPECT_FALSE(process_.Mask(s_)[kPieceAToBoxL]);
  EXPECT_FALSE(process_.Mask(s_)[kPieceAToBoxR]);
  process_.Restock(&s_, kTypeA);
  EXPECT_EQ(s_.feeder[kTypeA], 12);
}

TEST_F(ProcessTest, MountedToolGatesActions) {
  EXPECT_FALSE(process_.Valid(s_, kPieceAToBoxL, kCrateGripper));
  EXPECT_TRUE(process_.Valid(s_, kPieceAToBoxL, kComponentGripper));
  s_.crate[kTypeB] = 4;
  EXPECT_FALSE(process_.Valid(s_, kCrateOut, kComponentGripper));
  EXPECT_TRUE(process_.Valid(s_, kCrateOut, kCrateGripper));
}

TEST_F(ProcessTest, WaitAndToolChangeAlwaysValid) {
  s_.feeder = {0, 0};
  s_.tool = kCrateGripper;
  ActionMask m = process_.Mask(s_);
  EXPECT_TRUE(m[kWait]);
  EXPECT_TRUE(m[kToolChange]);
  EXPECT_FALSE(process_.AnyProductive(s_, kCrateGripper));
}

TEST_F(ProcessTest, OrderLimitsNewBoxesPerType) {
  // the order needs 8 boxes of A: the 9th cannot start
  s_.boxes_started[kTypeA] = 8;
  ActionMask m = process_.Mask(s_);
  EXPECT_FALSE(m[kPieceAToBoxL]);
  EXPECT_TRUE(m[kPieceBToBoxL]);
  // but a started box of A is finished
  s_.slot[kLeft].type = kTypeA;
  s_.slot[kLeft].fill = 3;
  EXPECT_TRUE(process_.Mask(s_)[kPieceAToBoxL]);
}

TEST_F(ProcessTest, OrderCompleteAndProgress) {
  EXPECT_DOUBLE_EQ(process_.Progress(s_), 0);
  s_.shipped = {2, 2};
  s_.boxes_delivered = 16;
  EXPECT_TRUE(process_.OrderComplete(s_));
  EXPECT_DOUBLE_EQ(process_.Progress(s_), 1);
}

}  // namespace
}  // namespace hrc
