#include "hrc/env/observation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace hrc {
namespace {

const ProcessState& S(const ObsContext& c) { return c.twin->state(); }
const HumanState& H(const ObsContext& c) { return c.twin->human(); }

void OneHot(int index, int n, double* raw) {
  for (int i = 0; i < n; ++i) raw[i] = i == index ? 1 : 0;
}

// "a, b, c": the labels of a table's rows, for a field's doc
template <typename Rows, typename Label>
std::string Labels(const Rows& rows, Label label) {
  std::string out;
  for (const auto& r : rows) out += (out.empty() ? "" : ", ") + std::string(label(r));
  return out;
}

// the fields every mode shares before the human's: robot, the cell's line and process fields
// (from its description), order progress. Each field with one entry per row of a table of the
// cell is as wide as that table (ObservationTest.EveryFillWritesExactlyItsField checks every
// field of every layout).
std::vector<ObsField> CellFields(const Cell& cell) {
  const int tools = cell.num_tools();
  std::vector<ObsField> fields = {
      {"robot", "tcp_position", 3, -3, 3, false, "TCP x, y, z in the world frame (m)",
       [](const ObsContext& c, double* r) { c.twin->TcpPosition(r); }},
      {"robot", "rail_position", 1, -1.7, 1.7, false, "carriage position on the rail (m)",
       [](const ObsContext& c, double* r) { r[0] = c.twin->rail_x(); }},
      {"robot", "mounted_tool", tools, 0, 1, false,
       "one-hot: " + Labels(cell.tools(),
                            [](const ToolDef& t) {
                              std::string n = t.name;
                              for (char& ch : n) ch = ch == '_' ? ' ' : ch;
                              return n;
                            }),
       [tools](const ObsContext& c, double* r) { OneHot(S(c).tool(), tools, r); }},
      {"robot", "speed_override", 1, 0, 1, false, "current SSM speed override",
       [](const ObsContext& c, double* r) { r[0] = c.twin->speed_override(); }},
  };
  // the description's rows: line fields read the line state given, process fields the twin's
  for (size_t row = 0; row < cell.observation().size(); ++row) {
    const ObsRowDef& d = cell.observation()[row];
    const int n = static_cast<int>(d.values.size());
    const bool line = d.group == kLineGroup;
    fields.push_back({d.group, d.name, n, d.lo, d.hi, false, d.doc,
                      [row, n, line](const ObsContext& c, double* r) {
                        const ProcessState& s = line ? *c.line : S(c);
                        for (int i = 0; i < n; ++i) {
                          r[i] = c.process->ObservationValue(s, static_cast<int>(row), i);
                        }
                      }});
  }
  fields.push_back({"process", "order_progress", 1, 0, 1, false, "fraction of the order done",
                    [](const ObsContext& c, double* r) { r[0] = c.process->Progress(S(c)); }});
  return fields;
}

// oracle mode: the human as the FSM knows it
// (built on first use: other translation units may ask during their static initialization)
std::vector<ObsField> OracleHuman(const Cell& cell) {
  const int zones = cell.num_zones(), tasks = cell.num_tasks();
  const std::string zone_names = Labels(cell.zones(), [](const SiteDef& z) { return z.label; });
  return {
      {kHumanGroup, "position", 2, -3.5, 3.5, false, "human x, y (m)",
       [](const ObsContext& c, double* r) { r[0] = H(c).position[0], r[1] = H(c).position[1]; }},
      {kHumanGroup, "velocity", 2, -3, 3, false, "human vx, vy (m/s)",
       [](const ObsContext& c, double* r) { r[0] = H(c).velocity[0], r[1] = H(c).velocity[1]; }},
      {kHumanGroup, "target_zone", zones, 0, 1, false, "one-hot destination: " + zone_names,
       [zones](const ObsContext& c, double* r) { OneHot(H(c).target_zone(), zones, r); }},
      {kHumanGroup, "activity", tasks, 0, 1, false,
       "one-hot task: " + Labels(cell.tasks(), [](const TaskDef& t) { return t.name; }),
       [tasks](const ObsContext& c, double* r) { OneHot(H(c).task, tasks, r); }},
      {kHumanGroup, "walking", 1, 0, 1, false, "the human is walking (else working)",
       [](const ObsContext& c, double* r) { r[0] = H(c).walking; }},
      {kHumanGroup, "separation", 1, 0, 4, true, "SSM separation robot-human (m)",
       [](const ObsContext& c, double* r) { r[0] = c.twin->separation(); }},
      {kHumanGroup, "dx_to_robot", 1, -5, 5, false, "human x minus rail x (m)",
       [](const ObsContext& c, double* r) { r[0] = H(c).position[0] - c.twin->rail_x(); }},
      {kHumanGroup, "task_time_left", 1, 0, 120, true,
       "seconds left in the human's task (estimate)",
       [](const ObsContext& c, double* r) { r[0] = c.twin->human_fsm().TaskTimeLeft(H(c)); }},
  };
}

// seed mode: the published reference's (the thesis's) view of the human: the oracle's fields
// without the task and the time left in it (walking, separation and dx_to_robot stay: functions
// of the position, target and robot pose the thesis observed)
std::vector<ObsField> SeedHuman(const Cell& cell) {
  std::vector<ObsField> out;
  for (const ObsField& f : OracleHuman(cell)) {
    if (f.name != "activity" && f.name != "task_time_left") out.push_back(f);
  }
  return out;
}

// tracked mode: what a tracker and goal inference give (no FSM internals)
const TrackerView& T(const ObsContext& c) { return *c.tracker; }
const IntentEstimate& I(const ObsContext& c) { return *c.intent; }
std::vector<ObsField> TrackedHuman(const Cell& cell) {
  const int zones = cell.num_zones();
  return {
      {kHumanGroup, "measured_position", 2, -3.5, 3.5, true, "latest tracked human x, y (m)",
       [](const ObsContext& c, double* r) { r[0] = T(c).position[0], r[1] = T(c).position[1]; }},
      {kHumanGroup, "measured_velocity", 2, -3, 3, true,
       "tracked human vx, vy over the velocity window (m/s)",
       [](const ObsContext& c, double* r) { r[0] = T(c).velocity[0], r[1] = T(c).velocity[1]; }},
      {kHumanGroup, "measurement_age", 1, 0, 2, true,
       "seconds since the reported position was true (latency plus time since it arrived)",
       [](const ObsContext& c, double* r) { r[0] = T(c).age_s; }},
      {kHumanGroup, "dx_to_robot", 1, -5, 5, true, "tracked human x minus rail x (m)",
       [](const ObsContext& c, double* r) { r[0] = T(c).position[0] - c.rail_x; }},
      {kIntentGroup, "zone_posterior", zones, 0, 1, false,
       "goal inference: posterior over the human's target zone (zones as in target_zone)",
       [zones](const ObsContext& c, double* r) {
         for (int z = 0; z < zones; ++z) r[z] = I(c).belief[z];
       }},
      {kIntentGroup, "standing", 1, 0, 1, false, "the human is taken to work at a zone",
       [](const ObsContext& c, double* r) { r[0] = I(c).standing_zone != kZoneNone; }},
      {kIntentGroup, "arrive_s", 1, 0, 30, true,
       "expected seconds until the human reaches its target",
       [](const ObsContext& c, double* r) { r[0] = I(c).arrive_s; }},
      {kIntentGroup, "leave_s", 1, 0, 120, true,
       "expected seconds until the human leaves its target",
       [](const ObsContext& c, double* r) { r[0] = I(c).leave_s; }},
      {kIntentGroup, "next_zone_posterior", zones, 0, 1, false,
       "goal inference: posterior over the zone the human goes to after its target (the line "
       "state's prior after each zone, weighted by the target posterior)",
       [zones](const ObsContext& c, double* r) {
         for (int z = 0; z < zones; ++z) r[z] = I(c).next[z];
       }},
      {kIntentGroup, "standing_s", 1, 0, 120, true,
       "seconds the human has worked at the zone it is taken to work at (0 while walking)",
       [](const ObsContext& c, double* r) { r[0] = I(c).standing_s; }},
  };
}

// the fields every mode shares after the human's: time, SSM
std::vector<ObsField> TailFields(const Cell& cell) {
  const int actions = cell.num_actions();
  return {
      {"time", "elapsed", 1, 0, 1, false, "simulated time over the episode time limit",
       [](const ObsContext& c, double* r) {
         r[0] = std::min(1.0, c.twin->time() / (60 * c.twin->config().env.time_limit_min));
       }},
      {"time", "last_action", actions, 0, 1, false, "one-hot last action (zeros before the first)",
       [actions](const ObsContext& c, double* r) { OneHot(c.last_action, actions, r); }},
      {"time", "last_duration", 1, 0, 60, true, "duration of the last step (s)",
       [](const ObsContext& c, double* r) { r[0] = c.last_duration; }},
      {"time", "idle", 1, 0, 60, true, "seconds since the robot last finished productive work",
       [](const ObsContext& c, double* r) { r[0] = c.idle_s; }},
      {"time", "halts", 1, 0, 40, true, "halts so far in the episode",
       [](const ObsContext& c, double* r) { r[0] = c.twin->counters().halts; }},
      {"ssm", "protective_distance", 1, 0, 3, false, "S_p of the current SSM parameters (m)",
       [](const ObsContext& c, double* r) { r[0] = c.twin->ssm().ProtectiveDistance(); }},
      {"ssm", "slow_distance", 1, 0, 4, false, "S_p + slow_margin (m)",
       [](const ObsContext& c, double* r) { r[0] = c.twin->ssm().SlowDistance(); }},
  };
}

std::vector<ObsField> Concat(std::initializer_list<std::vector<ObsField>> parts) {
  std::vector<ObsField> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

int SizeOf(const std::vector<ObsField>& table) {
  int n = 0;
  for (const ObsField& f : table) n += f.size;
  return n;
}

// one perception mode's layout: its table and the number of floats in it
struct Layout {
  PerceptionMode mode;
  std::vector<ObsField> fields;
  int dim;
};

// the layouts of a cell, built on first use and kept for the process's life, by the
// description's digest (a cell's layouts depend only on its description)
const Layout& LayoutOf(const Cell& cell, PerceptionMode mode) {
  static std::mutex mutex;
  static std::map<std::string, std::array<Layout, 3>> layouts;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = layouts.find(cell.digest());
  if (it == layouts.end()) {
    auto make = [&](PerceptionMode m, std::vector<ObsField> human) {
      Layout l{m, Concat({CellFields(cell), std::move(human), TailFields(cell)}), 0};
      l.dim = SizeOf(l.fields);
      return l;
    };
    it = layouts
             .emplace(cell.digest(),
                      std::array<Layout, 3>{make(PerceptionMode::kOracle, OracleHuman(cell)),
                                            make(PerceptionMode::kTracked, TrackedHuman(cell)),
                                            make(PerceptionMode::kSeed, SeedHuman(cell))})
             .first;
  }
  for (const Layout& l : it->second) {
    if (l.mode == mode) return l;
  }
  throw std::logic_error("observation: unknown perception mode");
}

}  // namespace

const std::vector<ObsField>& ObservationTable(const Cell& cell, PerceptionMode mode) {
  return LayoutOf(cell, mode).fields;
}
const std::vector<ObsField>& ObservationTable(PerceptionMode mode) {
  return ObservationTable(*DefaultCell(), mode);
}

int ObsDim(const Cell& cell, PerceptionMode mode) { return LayoutOf(cell, mode).dim; }
int ObsDim(PerceptionMode mode) { return ObsDim(*DefaultCell(), mode); }

bool IsPerceived(PerceptionMode mode, const ObsField& f) {
  return mode == PerceptionMode::kTracked && (f.group == kHumanGroup || f.group == kIntentGroup);
}

void FillGroup(const ObsContext& context, const char* group, double* raw) {
  int k = 0;
  for (const ObsField& f : ObservationTable(context.process->cell(), context.mode)) {
    if (f.group == group) f.fill(context, raw + k);
    k += f.size;
  }
}

int FieldOffset(const Cell& cell, PerceptionMode mode, const std::string& name) {
  int k = 0;
  for (const ObsField& f : ObservationTable(cell, mode)) {
    if (f.name == name) return k;
    k += f.size;
  }
  return -1;
}
int FieldOffset(PerceptionMode mode, const std::string& name) {
  return FieldOffset(*DefaultCell(), mode, name);
}

Observation NormalizeObservation(const Cell& cell, PerceptionMode mode, const double* raw) {
  Observation obs(ObsDim(cell, mode));
  int k = 0;
  for (const ObsField& f : ObservationTable(cell, mode)) {
    for (int i = 0; i < f.size; ++i, ++k) obs[k] = NormalizeObsValue(f, raw[k]);
  }
  return obs;
}
Observation NormalizeObservation(PerceptionMode mode, const double* raw) {
  return NormalizeObservation(*DefaultCell(), mode, raw);
}

namespace {
// a tracked layout's suffix for a leave model other than mean: "+NAME-leave"
constexpr const char* kLeaveSuffix = "-leave";
}  // namespace

std::string ObservationLayoutName(PerceptionMode mode, LeaveModel leave) {
  std::string name = PerceptionModeName(mode);
  if (mode == PerceptionMode::kTracked && leave != LeaveModel::kMean) {
    name += std::string("+") + LeaveModelName(leave) + kLeaveSuffix;
  }
  return name;
}

std::string ObservationLayoutSettings(const std::string& name) {
  const size_t plus = name.find('+');
  std::string out = "perception.mode=" + name.substr(0, plus);
  const std::string suffix = kLeaveSuffix;
  if (plus != std::string::npos && name.size() > plus + 1 + suffix.size() &&
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    out += " perception.intent_leave_model=" +
           name.substr(plus + 1, name.size() - plus - 1 - suffix.size());
  }
  return out;
}

float NormalizeObsValue(const ObsField& f, double raw) {
  const double v = 2 * (raw - f.lo) / (f.hi - f.lo) - 1;
  return static_cast<float>(std::clamp(v, -1.0, 1.0));
}

void BuildObservation(const ObsContext& context, float* out, double* raw_out) {
  if (!context.twin || !context.line || !context.process) {
    throw std::invalid_argument("BuildObservation: needs the twin, the line and its process");
  }
  const Cell& cell = context.process->cell();
  const std::vector<ObsField>& table = ObservationTable(cell, context.mode);
  const int dim = ObsDim(cell, context.mode);
  thread_local std::vector<double> raw;
  raw.resize(dim);
  if (context.mode == PerceptionMode::kTracked && (!context.tracker || !context.intent)) {
    throw std::invalid_argument("BuildObservation: tracked mode needs the tracker and intent");
  }
  int k = 0;
  for (const ObsField& f : table) {
    f.fill(context, raw.data() + k);
    for (int i = 0; i < f.size; ++i, ++k) out[k] = NormalizeObsValue(f, raw[k]);
  }
  if (raw_out) std::copy(raw.begin(), raw.end(), raw_out);
}

std::string ObservationTableMarkdown(PerceptionMode mode) {
  return ObservationTableMarkdown(*DefaultCell(), mode);
}

std::string ObservationTableMarkdown(const Cell& cell, PerceptionMode mode) {
  std::ostringstream s;
  s << "| offset | group | name | size | raw range (maps to [-1, 1]) | meaning |\n";
  s << "|---|---|---|---|---|---|\n";
  int k = 0;
  for (const ObsField& f : ObservationTable(cell, mode)) {
    s << "| " << k << " | " << f.group << " | `" << f.name << "` | " << f.size << " | [" << f.lo
      << ", " << f.hi << "]" << (f.clipped ? " clipped" : "") << " | " << f.doc << " |\n";
    k += f.size;
  }
  return s.str();
}

}  // namespace hrc
