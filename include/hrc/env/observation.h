// The observation layout: one table that is the single source of the layout, its normalization
// and its documentation (docs/DESIGN.md#observation).
#ifndef HRC_ENV_OBSERVATION_H_
#define HRC_ENV_OBSERVATION_H_

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/perception/intent.h"
#include "hrc/perception/tracker.h"
#include "hrc/twin/twin.h"

namespace hrc {

// One observation: ObsDim(mode) floats in the layout of the perception mode in force.
using Observation = std::vector<float>;

// What the observation is built from. The line fields read only `line` and `process`, the
// perceived fields (IsPerceived) only `tracker`, `intent` and `rail_x`, so hrc_serve fills them
// without a twin (FillGroup); the others read the twin.
struct ObsContext {
  const Twin* twin = nullptr;
  int last_action = -1;      // -1 before the first decision
  double last_duration = 0;  // s, of the last step
  double idle_s = 0;         // s since the robot last finished a productive action
  PerceptionMode mode = PerceptionMode::kOracle;
  const ProcessState* line = nullptr;      // the line state (the twin's)
  const Process* process = nullptr;        // the line's rules and numbers (the twin's)
  const TrackerView* tracker = nullptr;    // tracked mode: what the tracker reports
  const IntentEstimate* intent = nullptr;  // tracked mode: the goal-inference estimate
  double rail_x = 0;                       // tracked mode: the rail position (m)
};

// One entry of the observation table: `size` floats named `name` in `group`. Raw values in
// [lo, hi] map linearly onto [-1, 1]; values outside are clipped (only `clipped` fields may go
// outside in normal operation).
struct ObsField {
  std::string group;
  std::string name;
  int size;
  double lo, hi;
  bool clipped;
  std::string doc;
  std::function<void(const ObsContext& c, double* raw)> fill;
};

// The groups of fields a server fills without a twin (FillGroup).
inline constexpr char kLineGroup[] = "line";
inline constexpr char kHumanGroup[] = "human";
inline constexpr char kIntentGroup[] = "intent";

// Returns whether field `f` of `mode`'s table is perceived: tracked mode's human and intent
// fields, filled from the tracker's report, the goal-inference estimate and the rail position.
// A cell controller does not send them to hrc_serve: the server fills them from its session's
// tracker and goal filter. Oracle and seed mode read the twin and perceive nothing.
bool IsPerceived(PerceptionMode mode, const ObsField& f);

// Returns the observation table of `mode`, in layout order. Every mode shares the robot, line,
// process, time and SSM fields; oracle mode reads the human FSM (destination, task, time left),
// tracked mode only the tracker and the goal-inference filter, seed mode the published
// reference's (the thesis's) human fields: the oracle's without the task (`activity`) and the
// time left in it (`task_time_left`), keeping position, velocity, target zone and walking,
// separation and dx_to_robot (functions of the position and velocity the thesis observed).
// The table depends on the cell (its tools, zones, tasks, actions and line fields); the
// overloads without a cell are the embedded palletizing cell's.
const std::vector<ObsField>& ObservationTable(const Cell& cell,
                                              PerceptionMode mode = PerceptionMode::kOracle);
const std::vector<ObsField>& ObservationTable(PerceptionMode mode = PerceptionMode::kOracle);

// Returns the number of floats in the observation of `mode` (the sum of its table's sizes).
int ObsDim(const Cell& cell, PerceptionMode mode);
int ObsDim(PerceptionMode mode);

// Returns the name of the layout a policy observes in `mode` as checkpoints record it ("oracle",
// "tracked", "seed"); in tracked mode with the conditional leave model
// (perception.intent_leave_model), whose `leave_s` field is the expected stay given the time
// spent, "tracked+conditional-leave".
std::string ObservationLayoutName(PerceptionMode mode, LeaveModel leave = LeaveModel::kMean);

// Returns the settings that select layout `name`, as a user gives them ("perception.mode=tracked
// perception.intent_leave_model=conditional").
std::string ObservationLayoutSettings(const std::string& name);

// Returns raw value `raw` of field `f` mapped onto [-1, 1] and clipped, as BuildObservation
// normalizes it.
float NormalizeObsValue(const ObsField& f, double raw);

// Writes the normalized observation of `context.mode` into `out` (ObsDim floats). If `raw_out`
// is given it receives the raw values (before normalization and clipping).
void BuildObservation(const ObsContext& context, float* out, double* raw_out = nullptr);

// Writes the raw values of the fields of `context.mode`'s table in group `group` into `raw`
// (ObsDim values, at the fields' offsets; the other values stay as they are).
void FillGroup(const ObsContext& context, const char* group, double* raw);
// (the context's process names the cell)

// Returns the offset of field `name` in `mode`'s table (-1 if it has none).
int FieldOffset(const Cell& cell, PerceptionMode mode, const std::string& name);
int FieldOffset(PerceptionMode mode, const std::string& name);

// Returns the normalized observation of the raw values `raw` (ObsDim(mode) values).
Observation NormalizeObservation(const Cell& cell, PerceptionMode mode, const double* raw);
Observation NormalizeObservation(PerceptionMode mode, const double* raw);

// Returns the table of `mode` as Markdown (offset, group, name, size, raw range, meaning).
std::string ObservationTableMarkdown(const Cell& cell,
                                     PerceptionMode mode = PerceptionMode::kOracle);
std::string ObservationTableMarkdown(PerceptionMode mode = PerceptionMode::kOracle);

}  // namespace hrc

#endif  // HRC_ENV_OBSERVATION_H_
