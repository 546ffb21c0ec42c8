#include "hrc/twin/actions.h"

namespace hrc {
namespace {

using P = std::array<Place, 2>;
using K = VisitKey;
using D = Dwell;
using Op = Primitive;
using E = SegmentEvent;
using R = ValidityRule;

constexpr P kFeeder = {kPlaceFeederA, kPlaceFeederB};
constexpr P kSlotPiece = {kPlaceSlotLPiece, kPlaceSlotRPiece};
constexpr P kSlotBox = {kPlaceSlotLBox, kPlaceSlotRBox};
constexpr P kCrateBox = {kPlaceCrateABox, kPlaceCrateBBox};
constexpr P kCrate = {kPlaceCrateA, kPlaceCrateB};
constexpr P kPallet = {kPlacePalletA, kPlacePalletB};
constexpr P kStack = {kPlaceStackA, kPlaceStackB};
constexpr P kRack = {kPlaceRackComponent, kPlaceRackCrate};

// a piece from the feeder of `type` into the box in slot `side`
constexpr ActionDef PieceToBox(const char* name, int type, int side) {
  return {name,
          R::kPieceToBox,
          kComponentGripper,
          true,
          type,
          side,
          RewardEvent::kPiece,
          2,
          {{{kFeeder, K::kPieceType, D::kGrasp, Op::kGrasp, E::kPickPiece},
            {kSlotPiece, K::kSide, D::kRelease, Op::kRelease, E::kPlacePiece}}}};
}

// the closed box in slot `side` into the crate of its type
constexpr ActionDef BoxToCrate(const char* name, int side) {
  return {name,
          R::kBoxToCrate,
          kCrateGripper,
          true,
          kTypeNone,
          side,
          RewardEvent::kBox,
          2,
          {{{kSlotBox, K::kSide, D::kGrasp, Op::kGrasp, E::kPickBox},
            {kCrateBox, K::kBoxType, D::kRelease, Op::kRelease, E::kPlaceBox}}}};
}

// the table: order here is the action index
const std::array<ActionDef, kNumActions> kTable = {{
    PieceToBox("A->L", kTypeA, kLeft),
    PieceToBox("A->R", kTypeA, kRight),
    PieceToBox("B->L", kTypeB, kLeft),
    PieceToBox("B->R", kTypeB, kRight),
    BoxToCrate("L->crate", kLeft),
    BoxToCrate("R->crate", kRight),
    {"crate out",
     R::kCrateOut,
     kCrateGripper,
     true,
     kTypeNone,
     kNoSide,
     RewardEvent::kCrate,
     4,
     {{{kCrate, K::kShipType, D::kGrasp, Op::kGrasp, E::kPickCrate},
       {kPallet, K::kShipType, D::kRelease, Op::kRelease, E::kShipCrate},
       {kStack, K::kShipType, D::kGrasp, Op::kGrasp, E::kPickEmptyCrate},
       {kCrate, K::kShipType, D::kRelease, Op::kRelease, E::kPlaceCrate}}}},
    {"tool change",
     R::kAlways,
     kNoTool,
     false,
     kTypeNone,
     kNoSide,
     RewardEvent::kNone,
     2,
     {{{kRack, K::kTool, D::kToolLock, Op::kRelease, E::kDetachTool},
       {kRack, K::kOtherTool, D::kToolLock, Op::kGrasp, E::kAttachTool}}}},
    {"wait", R::kAlways, kNoTool, false, kTypeNone, kNoSide, RewardEvent::kNone, 0, {}},
}};

}  // namespace

const std::array<ActionDef, kNumActions>& ActionTable() { return kTable; }

const char* ActionName(int action) {
  return (action >= 0 && action < kNumActions) ? kTable[action].name : "?";
}

}  // namespace hrc
