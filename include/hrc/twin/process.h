// Process state and rules of the palletizing line (docs/DESIGN.md#process-rules). Pure logic:
// no MuJoCo.
#ifndef HRC_TWIN_PROCESS_H_
#define HRC_TWIN_PROCESS_H_

#include <array>

#include "hrc/base/config.h"
#include "hrc/twin/actions.h"

namespace hrc {

using ActionMask = std::array<bool, kNumActions>;

struct BoxSlot {
  bool present = true;
  int fill = 0;
  int type = kTypeNone;
  bool closed = false;
};

template <typename V>
void Fields(V& v, BoxSlot& s) {
  v(s.present, s.fill, s.type, s.closed);
}

// The logical state of the line; objects in the scene are drawn from it.
struct ProcessState {
  std::array<int, 2> feeder{};         // pieces at feeder A / B
  std::array<BoxSlot, 2> slot{};       // box slots L / R
  std::array<int, 2> crate{};          // boxes in the crate at station A / B
  std::array<int, 2> shipped{};        // full crates moved to the outbound pallet, per type
  std::array<int, 2> boxes_started{};  // boxes that received a first piece, per type
  std::array<int, 2> pieces_placed{};  // per type
  int boxes_delivered = 0;             // boxes put into crates
  int tool = kComponentGripper;
};

template <typename V>
void Fields(V& v, ProcessState& s) {
  v(s.feeder, s.slot, s.crate, s.shipped, s.boxes_started, s.pieces_placed, s.boxes_delivered,
    s.tool);
}

// The order's work still to do.
struct WorkLeft {
  int pieces = 0;  // pieces to place into boxes
  int boxes = 0;   // boxes to move into crates
  int crates = 0;  // crates to ship
};

// Applies the process rules to a ProcessState. Stateless apart from capacities.
class Process {
 public:
  explicit Process(const ProcessConfig& config);

  // Returns the initial state of an episode.
  ProcessState Initial() const;

  // Returns whether `action` may start in `state` with the given mounted `tool` (the action
  // table's tool and validity rule).
  bool Valid(const ProcessState& state, int action, int tool) const;

  // Returns the validity mask for the mounted tool. Wait and tool change are always valid.
  ActionMask Mask(const ProcessState& state) const;

  // Returns whether any productive action (not Wait, not tool change) is valid with `tool`.
  bool AnyProductive(const ProcessState& state, int tool) const;

  // Returns the work the order still needs in `state`.
  WorkLeft Remaining(const ProcessState& state) const;

  // Returns the crate station (type) that kCrateOut would serve, or -1 if no crate is full.
  int CrateToShip(const ProcessState& state) const;

  // Returns whether the whole order has been shipped.
  bool OrderComplete(const ProcessState& state) const;

  // Returns the fraction of the order done, in [0, 1] (boxes delivered and crates shipped).
  double Progress(const ProcessState& state) const;

  // Effects of the robot's and the human's operations on the state.
  void PickPiece(ProcessState* s, int type) const;
  void PlacePiece(ProcessState* s, int side, int type) const;
  void PickBox(ProcessState* s, int side) const;  // the slot becomes empty
  void PlaceBoxInCrate(ProcessState* s, int type) const;
  void ShipCrate(ProcessState* s, int type) const;  // a full crate leaves, an empty one comes
  void Restock(ProcessState* s, int type) const;
  void CloseLid(ProcessState* s, int side) const;
  void BringEmptyBox(ProcessState* s, int side) const;

  int ordered_crates(int type) const { return type == kTypeA ? order_a_ : order_b_; }
  const ProcessConfig& config() const { return config_; }

 private:
  ProcessConfig config_;
  int order_a_, order_b_;
};

}  // namespace hrc

#endif  // HRC_TWIN_PROCESS_H_
