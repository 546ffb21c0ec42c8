// The palletizing cell's rows by name, for tests that exercise its rules: its actions, zones,
// tasks, part types, slot sides and tools as indices read from the embedded description
// (configs/cells/palletizing.yaml), and its line state's variables by name. Nothing here is a
// literal index: every one is looked up, so a reordered description still passes.
#ifndef HRC_TESTS_PALLETIZING_H_
#define HRC_TESTS_PALLETIZING_H_

#include <stdexcept>
#include <string>

#include "hrc/twin/cell.h"
#include "hrc/twin/process.h"

namespace hrc {
namespace palletizing {

inline const Cell& Description() { return *DefaultCell(); }

inline int ActionIndex(const char* name) {
  const int a = Description().ActionIndex(name);
  if (a < 0) throw std::logic_error(std::string("palletizing: no action ") + name);
  return a;
}
inline int ZoneIndex(const char* name) {
  const int z = Description().ZoneIndex(name);
  if (z < 0) throw std::logic_error(std::string("palletizing: no zone ") + name);
  return z;
}
inline int TaskIndex(const char* name) {
  const int t = Description().TaskIndex(name);
  if (t < 0) throw std::logic_error(std::string("palletizing: no task ") + name);
  return t;
}
inline int PartIndex(const char* name) {
  const auto& parts = Description().parts();
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].name == name) return static_cast<int>(i);
  }
  throw std::logic_error(std::string("palletizing: no part ") + name);
}
inline int ToolIndex(const char* name) {
  const auto& tools = Description().tools();
  for (size_t i = 0; i < tools.size(); ++i) {
    if (tools[i].name == name) return static_cast<int>(i);
  }
  throw std::logic_error(std::string("palletizing: no tool ") + name);
}
inline int StationIndex(const char* name) {
  const auto& stations = Description().stations();
  for (size_t i = 0; i < stations.size(); ++i) {
    if (stations[i].name == name) return static_cast<int>(i);
  }
  throw std::logic_error(std::string("palletizing: no station ") + name);
}
// Returns the index of state variable `name` (e.g. "box_L.fill").
inline int Fluent(const std::string& name) {
  const int f = Description().FluentIndex(name);
  if (f < 0) throw std::logic_error("palletizing: no state variable " + name);
  return f;
}

}  // namespace palletizing

// the palletizing cell's actions
inline const int kPieceAToBoxL = palletizing::ActionIndex("A->L");
inline const int kPieceAToBoxR = palletizing::ActionIndex("A->R");
inline const int kPieceBToBoxL = palletizing::ActionIndex("B->L");
inline const int kPieceBToBoxR = palletizing::ActionIndex("B->R");
inline const int kBoxLToCrate = palletizing::ActionIndex("L->crate");
inline const int kBoxRToCrate = palletizing::ActionIndex("R->crate");
inline const int kCrateOut = palletizing::ActionIndex("crate out");
inline const int kToolChange = palletizing::ActionIndex("tool change");
inline const int kWait = palletizing::ActionIndex("wait");
inline const int kNumActions = palletizing::Description().num_actions();

// its human zones and tasks
inline const int kZoneFeederA = palletizing::ZoneIndex("feeder_A");
inline const int kZoneSlotL = palletizing::ZoneIndex("slot_L");
inline const int kZoneSlotR = palletizing::ZoneIndex("slot_R");
inline const int kZoneFeederB = palletizing::ZoneIndex("feeder_B");
inline const int kZoneShelf = palletizing::ZoneIndex("shelf");
inline const int kZoneBoxStack = palletizing::ZoneIndex("box_stack");
inline const int kZoneDesk = palletizing::ZoneIndex("desk");
inline const int kNumHumanZones = palletizing::Description().num_zones();
inline const int kRestockA = palletizing::TaskIndex("restock A");
inline const int kRestockB = palletizing::TaskIndex("restock B");
inline const int kCloseLidL = palletizing::TaskIndex("close lid L");
inline const int kCloseLidR = palletizing::TaskIndex("close lid R");
inline const int kBringBoxL = palletizing::TaskIndex("bring box L");
inline const int kBringBoxR = palletizing::TaskIndex("bring box R");
inline const int kDeskWork = palletizing::TaskIndex("desk work");
inline const int kNumHumanTasks = palletizing::Description().num_tasks();

// its part types and tools (their values in the line state), and the two slot sides as
// PalletLine names them
inline constexpr int kTypeNone = -1;  // `none` in a description's expressions
inline const int kTypeA = palletizing::PartIndex("A");
inline const int kTypeB = palletizing::PartIndex("B");
inline const int kComponentGripper = palletizing::ToolIndex("component_gripper");
inline const int kCrateGripper = palletizing::ToolIndex("crate_gripper");
inline constexpr int kLeft = 0, kRight = 1;  // box_L, box_R

// The palletizing line state's variables by what they were before the cell became data: the
// feeders, the box slots, the crates and the order's counters (indices by part type or side).
struct PalletLine {
  ProcessState* s;
  int& feeder(int type) const {
    return s->v[palletizing::Fluent(type == kTypeB ? "feeder_B.level" : "feeder_A.level")];
  }
  int& present(int side) const { return s->v[palletizing::Fluent(Box(side) + ".present")]; }
  int& fill(int side) const { return s->v[palletizing::Fluent(Box(side) + ".fill")]; }
  int& type(int side) const { return s->v[palletizing::Fluent(Box(side) + ".type")]; }
  int& closed(int side) const { return s->v[palletizing::Fluent(Box(side) + ".closed")]; }
  int& crate(int type) const {
    return s->v[palletizing::Fluent(type == kTypeB ? "crate_B.fill" : "crate_A.fill")];
  }
  int& shipped(int type) const {
    return s->v[palletizing::Fluent(type == kTypeB ? "shipped_B" : "shipped_A")];
  }
  int& started(int type) const {
    return s->v[palletizing::Fluent(type == kTypeB ? "started_B" : "started_A")];
  }
  int& placed(int type) const {
    return s->v[palletizing::Fluent(type == kTypeB ? "placed_B" : "placed_A")];
  }
  int& delivered() const { return s->v[palletizing::Fluent("delivered")]; }
  int& tool() const { return s->v[0]; }
  static std::string Box(int side) { return side == kRight ? "box_R" : "box_L"; }
};

// The same, read-only.
struct ConstPalletLine {
  const ProcessState* s;
  int feeder(int type) const { return PalletLine{const_cast<ProcessState*>(s)}.feeder(type); }
  int present(int side) const { return PalletLine{const_cast<ProcessState*>(s)}.present(side); }
  int fill(int side) const { return PalletLine{const_cast<ProcessState*>(s)}.fill(side); }
  int type(int side) const { return PalletLine{const_cast<ProcessState*>(s)}.type(side); }
  int closed(int side) const { return PalletLine{const_cast<ProcessState*>(s)}.closed(side); }
  int crate(int type) const { return PalletLine{const_cast<ProcessState*>(s)}.crate(type); }
  int shipped(int type) const { return PalletLine{const_cast<ProcessState*>(s)}.shipped(type); }
  int started(int type) const { return PalletLine{const_cast<ProcessState*>(s)}.started(type); }
  int placed(int type) const { return PalletLine{const_cast<ProcessState*>(s)}.placed(type); }
  int delivered() const { return PalletLine{const_cast<ProcessState*>(s)}.delivered(); }
};

inline PalletLine Line(ProcessState* s) { return {s}; }
inline ConstPalletLine Line(const ProcessState& s) { return {&s}; }

}  // namespace hrc

#endif  // HRC_TESTS_PALLETIZING_H_
