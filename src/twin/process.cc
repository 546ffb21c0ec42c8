#include "hrc/twin/process.h"

#include <algorithm>
#include <stdexcept>

namespace hrc {

Process::Process(const ProcessConfig& config)
    : config_(config), order_a_(config.order_crates_a), order_b_(config.order_crates_b) {}

ProcessState Process::Initial() const {
  ProcessState s;
  s.feeder = {config_.feeder_initial, config_.feeder_initial};
  return s;
}

bool Process::Valid(const ProcessState& s, int action, int tool) const {
  if (action < 0 || action >= kNumActions) return false;
  const ActionDef& def = ActionInfo(action);
  if (def.tool != kNoTool && tool != def.tool) return false;
  switch (def.rule) {
    case ValidityRule::kPieceToBox: {
      const BoxSlot& b = s.slot[def.side];
      if (s.feeder[def.type] <= 0) return false;
      if (!b.present || b.closed || b.fill >= config_.box_capacity) return false;
      // single type constraint
      if (b.type != kTypeNone) return b.type == def.type;
      // an empty box may start a new box of this type only if the order still needs one
      return s.boxes_started[def.type] < ordered_crates(def.type) * config_.crate_capacity;
    }
    case ValidityRule::kBoxToCrate: {
      const BoxSlot& b = s.slot[def.side];
      if (!b.present || !b.closed) return false;
      // homogeneity: the box goes to the crate station of its type
      return s.crate[b.type] < config_.crate_capacity;
    }
    case ValidityRule::kCrateOut:
      return CrateToShip(s) >= 0;
    case ValidityRule::kAlways:
      return true;
  }
  return false;
}

ActionMask Process::Mask(const ProcessState& s) const {
  ActionMask m{};
  for (int a = 0; a < kNumActions; ++a) m[a] = Valid(s, a, s.tool);
  return m;
}

bool Process::AnyProductive(const ProcessState& s, int tool) const {
  for (int a = 0; a < kNumActions; ++a) {
    if (IsProductive(a) && Valid(s, a, tool)) return true;
  }
  return false;
}

int Process::CrateToShip(const ProcessState& s) const {
  for (int t = 0; t < 2; ++t) {
    if (s.crate[t] >= config_.crate_capacity && s.shipped[t] < ordered_crates(t)) return t;
  }
  return -1;
}

bool Process::OrderComplete(const ProcessState& s) const {
  return s.shipped[kTypeA] >= order_a_ && s.shipped[kTypeB] >= order_b_;
}

WorkLeft Process::Remaining(const ProcessState& s) const {
  const int crates = order_a_ + order_b_;
  const int boxes = crates * config_.crate_capacity;
  WorkLeft left;
  left.pieces = std::max(0, boxes * config_.box_capacity - s.pieces_placed[0] - s.pieces_placed[1]);
  left.boxes = std::max(0, boxes - s.boxes_delivered);
  left.crates = std::max(0, crates - s.shipped[0] - s.shipped[1]);
  return left;
}

double Process::Progress(const ProcessState& s) const {
  double total_boxes = (order_a_ + order_b_) * config_.crate_capacity;
  double total = total_boxes + order_a_ + order_b_;
  return std::min(1.0, (s.boxes_delivered + s.shipped[0] + s.shipped[1]) / total);
}

void Process::PickPiece(ProcessState* s, int type) const {
  if (s->feeder[type] <= 0) throw std::logic_error("PickPiece: feeder empty");
  --s->feeder[type];
}

void Process::PlacePiece(ProcessState* s, int side, int type) const {
  BoxSlot& b = s->slot[side];
  if (b.type == kTypeNone) {
    b.type = type;
    ++s->boxes_started[type];
  }
  ++b.fill;
  ++s->pieces_placed[type];
}

void Process::PickBox(ProcessState* s, int side) const { s->slot[side] = BoxSlot{false}; }

void Process::PlaceBoxInCrate(ProcessState* s, int type) const {
  ++s->crate[type];
  ++s->boxes_delivered;
}

void Process::ShipCrate(ProcessState* s, int type) const {
  s->crate[type] = 0;
  ++s->shipped[type];
}

void Process::Restock(ProcessState* s, int type) const {
  s->feeder[type] = config_.feeder_capacity;
}

void Process::CloseLid(ProcessState* s, int side) const {
  BoxSlot& b = s->slot[side];
  if (b.present && b.fill >= config_.box_capacity) b.closed = true;
}

void Process::BringEmptyBox(ProcessState* s, int side) const {
  if (!s->slot[side].present) s->slot[side] = BoxSlot{};
}

}  // namespace hrc
