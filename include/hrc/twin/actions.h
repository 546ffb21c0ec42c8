// The robot's actions: one table that says, for each action, its name, the tool it needs, the
// stations it visits, its validity rule, its motion primitives and the reward event it earns
// (docs/DESIGN.md#the-decision-process). Process rules, the motion planner, the twin, the
// environment, the policies and the observation all read this table; adding an action is one row.
#ifndef HRC_TWIN_ACTIONS_H_
#define HRC_TWIN_ACTIONS_H_

#include <array>

#include "hrc/twin/layout.h"

namespace hrc {

enum PieceType : int { kTypeNone = -1, kTypeA = 0, kTypeB = 1 };
enum Tool : int { kComponentGripper = 0, kCrateGripper = 1, kNoTool = -1 };
enum Side : int { kLeft = 0, kRight = 1, kNoSide = -1 };  // box slots L / R

// The 9 high-level robot actions, in the order of the action table.
enum Action : int {
  kPieceAToBoxL = 0,
  kPieceAToBoxR,
  kPieceBToBoxL,
  kPieceBToBoxR,
  kBoxLToCrate,
  kBoxRToCrate,
  kCrateOut,
  kToolChange,
  kWait,
  kNumActions
};

// What a segment's end does to the logical state (arg: the visit's key, see VisitKey).
enum class SegmentEvent : int {
  kNone = 0,
  kPickPiece,   // arg: piece type
  kPlacePiece,  // arg: side; arg2: piece type
  kPickBox,     // arg: side
  kPlaceBox,    // arg: crate type
  kPickCrate,   // arg: crate type (full crate leaves its station)
  kShipCrate,   // arg: crate type
  kPickEmptyCrate,
  kPlaceCrate,  // arg: crate type (empty crate at its station)
  kDetachTool,  // arg: tool
  kAttachTool,  // arg: tool
};

// The primitive a segment belongs to (for timelines and statistics).
enum class Primitive : int {
  kTransfer = 0,
  kApproach,
  kDescend,
  kGrasp,
  kRelease,
  kRetreat,
  kReturn
};

// When an action may start (besides the tool it needs).
enum class ValidityRule : int {
  kPieceToBox,  // feeder of the type not empty; the slot's box open, not full, of this type (or
                // empty while the order still needs a box of this type)
  kBoxToCrate,  // the slot holds a closed box and its type's crate has room
  kCrateOut,    // a crate is full and its type's order is not shipped yet
  kAlways,      // tool change, wait
};

// Which of a visit's two places is meant, chosen from the action and the state at the decision.
enum class VisitKey : int {
  kPieceType,  // the action's piece type
  kSide,       // the action's slot side
  kBoxType,    // the type of the box in the action's slot
  kShipType,   // the crate type that is shipped (Process::CrateToShip)
  kTool,       // the mounted tool
  kOtherTool,  // the tool that is not mounted
};

// How long the robot dwells at a visit's work point (robot.grasp_s, release_s, tool_lock_s).
enum class Dwell : int { kGrasp, kRelease, kToolLock };

// What a completed action earns (reward.piece, reward.box, reward.crate).
enum class RewardEvent : int { kNone, kPiece, kBox, kCrate };

// One station visit: go above the place, descend, dwell (the event happens at its end), retreat.
struct Visit {
  std::array<Place, 2> places;  // indexed by the key's value (0 or 1)
  VisitKey key;
  Dwell dwell;
  Primitive op;
  SegmentEvent event;
};

// One row of the action table.
struct ActionDef {
  const char* name;  // short and stable, e.g. "A->L"
  ValidityRule rule;
  int tool;         // the tool the action needs (kNoTool: any)
  bool productive;  // moves the order forward (not a tool change, not Wait)
  int type;         // piece type (kTypeNone if none)
  int side;         // box slot (kNoSide if none)
  RewardEvent reward;
  int num_visits;  // 0: the robot does not move
  std::array<Visit, 4> visits;
};

// Returns the action table, indexed by Action.
const std::array<ActionDef, kNumActions>& ActionTable();

// Returns the table row of `action` (which must be in [0, kNumActions)).
inline const ActionDef& ActionInfo(int action) { return ActionTable()[action]; }

// Returns a short stable name of `action`, e.g. "A->L" ("?" if out of range).
const char* ActionName(int action);

// Returns the tool that is not `tool`.
inline int OtherTool(int tool) {
  return tool == kComponentGripper ? kCrateGripper : kComponentGripper;
}

// Returns whether `action` is productive (see ActionDef::productive).
inline bool IsProductive(int action) { return ActionInfo(action).productive; }

}  // namespace hrc

#endif  // HRC_TWIN_ACTIONS_H_
