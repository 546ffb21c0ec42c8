// A cell description: the parts, sources, containers, tools, stations, robot actions, human
// tasks and order of one collaborative cell, read from a YAML file next to its MJCF
// (docs/cells.md). Everything the twin, the environment and the policies know about the cell's
// shape comes from here; nothing in C++ names a part, a slot or an action of a particular cell.
// Pure data and logic: no MuJoCo.
#ifndef HRC_TWIN_CELL_H_
#define HRC_TWIN_CELL_H_

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell_expr.h"

namespace hrc {

// Thrown for a bad cell description; the message starts "FILE:LINE: " and names the row at
// fault.
class CellError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The largest cell a description may declare (fixed so that line and human states stay
// copyable values; a description over a bound is refused naming it).
inline constexpr int kMaxFluents = 64;   // integer state variables of the line
inline constexpr int kMaxActions = 32;   // robot actions
inline constexpr int kMaxStations = 48;  // robot work points
inline constexpr int kMaxZones = 16;     // human work points
inline constexpr int kMaxTasks = 24;     // human tasks
inline constexpr int kMaxTools = 4;
inline constexpr int kMaxLegs = 4;    // legs of one human task
inline constexpr int kMaxDuring = 8;  // assignments of one task whose effects run during its work
inline constexpr int kMaxVisits = 6;  // station visits of one action

// How long the robot dwells at a visit's work point (robot.grasp_s, release_s, tool_lock_s).
enum class Dwell : int { kGrasp, kRelease, kToolLock };

// The primitive a motion segment belongs to (for timelines and statistics).
enum class Primitive : int {
  kTransfer = 0,
  kApproach,
  kDescend,
  kGrasp,
  kRelease,
  kRetreat,
  kReturn
};

// What an action is to the environment and the policies.
enum class ActionRole : int {
  kWork,        // moves the robot through its visits
  kToolChange,  // swaps the mounted tool (its visits detach one and attach the other)
  kWait,        // the robot stays where it is until the line or the human changes
};

// What a visit does to the tool on the flange.
enum class ToolOp : int { kNone, kDetach, kAttach };

// One assignment: `fluent` = value or `fluent` += value.
struct Assignment {
  int fluent = 0;
  bool add = false;
  Expr value;
};

// Assignments applied in order when all of `when` hold (evaluated once, before the first).
struct EffectGroup {
  std::vector<Expr> when;
  std::vector<Assignment> assign;
  int line = 0;
};

// One station visit: go above the station, descend, dwell (the effects happen at its end),
// retreat.
struct VisitDef {
  int station = 0;
  Dwell dwell = Dwell::kGrasp;
  Primitive primitive = Primitive::kGrasp;
  std::vector<EffectGroup> effects;
  int payload = -1;  // the payload on the flange after the visit (kPayloads index); -1: as before
  ToolOp tool_op = ToolOp::kNone;
  int tool = -1;  // kAttach: the tool attached (-1: the tool the action's variant names)
  int line = 0;
};

// One grounded form of an action: when `when` holds (and the action's tool is mounted), the
// robot makes these visits. An action is valid when any variant is; the first valid one runs.
struct VariantDef {
  std::vector<Expr> when;
  std::vector<VisitDef> visits;
  int line = 0;
};

// One row of the action table.
struct ActionDef {
  std::string name;  // short and stable, e.g. "A->L"
  ActionRole role = ActionRole::kWork;
  int tool = -1;                     // the tool the action needs (-1: any)
  bool productive = false;           // moves the order forward (work, unless `productive: false`)
  std::vector<VariantDef> variants;  // empty for the wait action
  int line = 0;
};

// An integer state variable of the line, with its bounds and initial value (expressions over
// parameters).
struct FluentDef {
  std::string name;
  Expr initial, lo, hi;
  int line = 0;
};

// A number of the description, either its own value or a configuration key's.
struct ParameterDef {
  std::string name;
  std::string key;  // e.g. "process.box_capacity"; empty: `value` (cell.NAME sets it)
  double value = 0;
  double min = -1e9, max = 1e9;  // what cell.NAME may set it to (`range`)
  int line = 0;
};

// A work-time or weight range: a configuration key's (randomizable) or the description's own.
struct RangeRef {
  std::string key;  // e.g. "human.pick_s" (its .min and .max); empty: `value`
  Range value;
};

// A named place with the MJCF site that marks it.
struct SiteDef {
  std::string name;
  std::string site;
  std::string label;   // readable name (timelines, docs)
  bool bench = false;  // zones: the human shares the bench with the robot there
  int line = 0;
};

struct ToolDef {
  std::string name;
  std::string geom;  // the tool's geom on the flange
  std::string rack;  // the mocap body that shows it on its rack when not mounted ("" if none)
  int line = 0;
};

struct PartDef {
  std::string name;
  int line = 0;
};

// A source of parts (a feeder, a bin) whose level a human task refills.
struct SourceDef {
  std::string name;
  int part = 0;
  int fluent = 0;  // the level
  std::string refilled_by;
  int line = 0;
};

// A container (a box in a slot, a crate, a kit tray, a pallet).
struct ContainerDef {
  std::string name;
  std::vector<std::string> holds;                       // part or container names
  int fill = -1, present = -1, type = -1, closed = -1;  // its fluents (-1: none)
  int line = 0;
};

// One leg of a human task: walk to `zone`, then work there for a time drawn from `work`.
struct LegDef {
  int zone = 0;
  RangeRef work;
};

// When a human task's effects change the line (the task's `effects_at`): at the end of its last
// leg's work (the default), when that work starts (the human arrives at the last zone), or
// during it: each assignment moves its variable in unit steps, evenly over the work (the k-th of
// n steps when k/n of it is done; n fixed when the work starts: |value - variable| for `=`,
// |value| for `+=`), as a feeder's level rises part by part while the operator loads it.
enum class EffectTiming { kEnd, kStart, kDuring };

// Returns "end", "start" or "during".
const char* EffectTimingName(EffectTiming t);

// One row of the human's task table.
struct TaskDef {
  std::string name;
  int weight = 0;          // the weight group
  std::vector<Expr> when;  // the line calls for the task (else its weight is 0)
  // optional: the weight scales with the deficit (capacity - level) / capacity, times `boost`
  // when level <= below
  Expr level, capacity, below, boost;
  std::vector<LegDef> legs;
  std::vector<EffectGroup> effects;  // applied as `effects_at` says
  EffectTiming effects_at = EffectTiming::kEnd;
  int line = 0;
};

struct WeightDef {
  std::string name;
  RangeRef range;
  int line = 0;
};

// What completed work earns: reward.<key> times the change of `count`; `total` is the order's.
struct RewardDef {
  int key = 0;  // kRewardKeys index
  Expr count, total;
  bool progress = false;  // counts towards Process::Progress
  int line = 0;
};

// The reward keys a description may name, in the order the reward adds them.
inline constexpr std::array<const char*, 3> kRewardKeys = {"piece", "box", "crate"};

// One observation field of the line, written as expressions (one per value).
struct ObsRowDef {
  std::string group;  // "line" or "process"
  std::string name;
  std::vector<Expr> values;
  double lo = 0, hi = 1;
  std::string doc;
  int line = 0;
};

// One row of what the scene shows of the line state.
struct DisplayDef {
  enum Kind { kCount, kShown, kBody } kind = kCount;
  std::string geoms;  // kCount: numbered geoms PREFIX0..; kShown: one geom; kBody: mocap body
  Expr value;         // kCount: how many are shown; else shown when nonzero
  Expr shown;         // kCount: all hidden when zero (empty: always)
  std::vector<std::string> colour_of;  // kCount: geoms whose colour the shown ones take
  Expr colour;                         // index into colour_of (clamped)
  int line = 0;
};

// A loaded cell description. Immutable after Load; shared by every twin.
class Cell {
 public:
  // Loads the description at `path` ("" or "palletizing": the embedded palletizing cell).
  // Throws CellError with file:line and the name at fault.
  static std::shared_ptr<const Cell> Load(const std::string& path);

  // Parses description text; `source` names it in messages, `dir` resolves its relative MJCF.
  static std::shared_ptr<const Cell> Parse(const std::string& text, const std::string& source,
                                           const std::string& dir);

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  // The MJCF next to the description ("" for the embedded cell's embedded MJCF).
  const std::string& mjcf() const { return mjcf_; }
  // A digest of the description's text (FNV-1a 64, hex): checkpoints record it.
  const std::string& digest() const { return digest_; }

  int num_actions() const { return static_cast<int>(actions_.size()); }
  int num_fluents() const { return static_cast<int>(fluents_.size()); }
  int num_stations() const { return static_cast<int>(stations_.size()); }
  int num_zones() const { return static_cast<int>(zones_.size()); }
  int num_tasks() const { return static_cast<int>(tasks_.size()); }
  int num_tools() const { return static_cast<int>(tools_.size()); }

  const std::vector<ActionDef>& actions() const { return actions_; }
  const ActionDef& action(int a) const { return actions_[a]; }
  const std::vector<FluentDef>& fluents() const { return fluents_; }
  const std::vector<ParameterDef>& parameters() const { return parameters_; }
  const std::vector<SiteDef>& stations() const { return stations_; }
  const std::vector<SiteDef>& zones() const { return zones_; }
  const std::vector<ToolDef>& tools() const { return tools_; }
  const std::vector<PartDef>& parts() const { return parts_; }
  const std::vector<SourceDef>& sources() const { return sources_; }
  const std::vector<ContainerDef>& containers() const { return containers_; }
  const std::vector<TaskDef>& tasks() const { return tasks_; }
  const std::vector<WeightDef>& weights() const { return weights_; }
  const std::vector<RewardDef>& rewards() const { return rewards_; }
  const std::vector<Expr>& complete() const { return complete_; }
  int complete_line() const { return complete_line_; }
  const std::vector<ObsRowDef>& observation() const { return observation_; }
  const std::vector<DisplayDef>& display() const { return display_; }

  int wait_action() const { return wait_; }
  int tool_change_action() const { return tool_change_; }  // -1 with one tool
  int start_zone() const { return start_zone_; }
  int idle_task() const { return idle_task_; }
  int initial_tool() const { return 0; }

  // Returns the index of the named row, or -1.
  int ActionIndex(const std::string& name) const;
  int ZoneIndex(const std::string& name) const;
  int TaskIndex(const std::string& name) const;
  int FluentIndex(const std::string& name) const;

  // Returns the action's name ("?" out of range).
  const char* ActionName(int action) const;
  const char* TaskName(int task) const;

  // Returns "FILE:LINE" of a row's line.
  std::string At(int line) const { return source_ + ":" + std::to_string(line); }

 private:
  friend class CellReader;
  friend std::shared_ptr<const Cell> DefaultCell();
  Cell() = default;

  std::string name_, source_, mjcf_, digest_;
  std::vector<ParameterDef> parameters_;
  std::vector<FluentDef> fluents_;
  std::vector<PartDef> parts_;
  std::vector<ToolDef> tools_;
  std::vector<SiteDef> stations_, zones_;
  std::vector<SourceDef> sources_;
  std::vector<ContainerDef> containers_;
  std::vector<ActionDef> actions_;
  std::vector<WeightDef> weights_;
  std::vector<TaskDef> tasks_;
  std::vector<RewardDef> rewards_;
  std::vector<Expr> complete_;
  int complete_line_ = 0;
  std::vector<ObsRowDef> observation_;
  std::vector<DisplayDef> display_;
  int wait_ = -1, tool_change_ = -1, start_zone_ = 0, idle_task_ = 0;
};

// Returns the embedded palletizing cell's description text (configs/cells/palletizing.yaml).
const char* DefaultCellYaml();

// Returns the embedded palletizing cell (loaded once).
std::shared_ptr<const Cell> DefaultCell();

}  // namespace hrc

#endif  // HRC_TWIN_CELL_H_
