#include "hrc/env/observation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace hrc {
namespace {

const ProcessState& S(const ObsContext& c) { return c.twin->state(); }
const ProcessState& L(const ObsContext& c) { return *c.line; }
const HumanState& H(const ObsContext& c) { return c.twin->human(); }

void OneHot(int index, int n, double* raw) {
  for (int i = 0; i < n; ++i) raw[i] = i == index ? 1 : 0;
}

// the widths of the fields with one entry per row of a table or per element of the state, each
// written once: a field declares its width and its fill writes that many values
// (ObservationTest.EveryFillWritesExactlyItsField checks every field of every layout)
template <typename Array>
constexpr int kWidth = static_cast<int>(std::tuple_size_v<std::remove_cvref_t<Array>>);
constexpr int kActionWidth = kWidth<decltype(ActionTable())>;   // the action table
constexpr int kZoneWidth = kWidth<decltype(HumanZoneTable())>;  // the human's zones
constexpr int kTaskWidth = kWidth<decltype(HumanTaskTable())>;  // the human's tasks
constexpr int kFeederWidth = kWidth<decltype(ProcessState::feeder)>;
constexpr int kSlotWidth = kWidth<decltype(ProcessState::slot)>;
constexpr int kCrateWidth = kWidth<decltype(ProcessState::crate)>;
constexpr int kTypeWidth = kWidth<decltype(ProcessState::shipped)>;  // per piece type
constexpr int kToolWidth = 2;  // the component gripper and the crate gripper

// the fields every mode shares before the human's: robot, line, process
// (built on first use: other translation units may ask during their static initialization)
const std::vector<ObsField>& CellFields() {
  static const std::vector<ObsField> fields = {
      {"robot", "tcp_position", 3, -3, 3, false, "TCP x, y, z in the world frame (m)",
       [](const ObsContext& c, double* r) { c.twin->TcpPosition(r); }},
      {"robot", "rail_position", 1, -1.7, 1.7, false, "carriage position on the rail (m)",
       [](const ObsContext& c, double* r) { r[0] = c.twin->rail_x(); }},
      {"robot", "mounted_tool", kToolWidth, 0, 1, false,
       "one-hot: component gripper, crate gripper",
       [](const ObsContext& c, double* r) { OneHot(S(c).tool, kToolWidth, r); }},
      {"robot", "speed_override", 1, 0, 1, false, "current SSM speed override",
       [](const ObsContext& c, double* r) { r[0] = c.twin->speed_override(); }},
      {kLineGroup, "feeder_level", kFeederWidth, 0, 12, false, "pieces at feeder A, B",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kFeederWidth; ++i) r[i] = L(c).feeder[i];
       }},
      {kLineGroup, "slot_present", kSlotWidth, 0, 1, false, "a box is in slot L, R",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kSlotWidth; ++i) r[i] = L(c).slot[i].present;
       }},
      {kLineGroup, "slot_fill", kSlotWidth, 0, 1, false,
       "fill of the box in slot L, R (fraction of capacity)",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kSlotWidth; ++i) {
           r[i] = L(c).slot[i].fill / double(c.process->box_capacity);
         }
       }},
      {kLineGroup, "slot_type_a", kSlotWidth, 0, 1, false, "the box in slot L, R holds type A",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kSlotWidth; ++i) r[i] = L(c).slot[i].type == kTypeA;
       }},
      {kLineGroup, "slot_type_b", kSlotWidth, 0, 1, false, "the box in slot L, R holds type B",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kSlotWidth; ++i) r[i] = L(c).slot[i].type == kTypeB;
       }},
      {kLineGroup, "slot_closed", kSlotWidth, 0, 1, false, "the box in slot L, R is closed",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kSlotWidth; ++i) r[i] = L(c).slot[i].closed;
       }},
      {kLineGroup, "crate_fill", kCrateWidth, 0, 1, false,
       "fill of crate A, B (fraction of capacity)",
       [](const ObsContext& c, double* r) {
         double cap = c.process->crate_capacity;
         for (int i = 0; i < kCrateWidth; ++i) r[i] = L(c).crate[i] / cap;
       }},
      {"process", "crates_shipped", kTypeWidth, 0, 1, false,
       "crates of A, B shipped (fraction of the order)",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kTypeWidth; ++i) {
           r[i] = S(c).shipped[i] / std::max(1.0, double(c.twin->process().ordered_crates(i)));
         }
       }},
      {"process", "boxes_to_start", kTypeWidth, 0, 1, false,
       "boxes of A, B the order still needs started (fraction of the order)",
       [](const ObsContext& c, double* r) {
         for (int i = 0; i < kTypeWidth; ++i) {
           double need =
               c.twin->process().ordered_crates(i) * c.twin->process().config().crate_capacity;
           r[i] = need > 0 ? (need - S(c).boxes_started[i]) / need : 0;
         }
       }},
      {"process", "order_progress", 1, 0, 1, false, "fraction of the order done",
       [](const ObsContext& c, double* r) { r[0] = c.twin->process().Progress(S(c)); }},
  };
  return fields;
}

// oracle mode: the human as the FSM knows it
// (built on first use: other translation units may ask during their static initialization)
const std::vector<ObsField>& OracleHuman() {
  static const std::vector<ObsField> fields = {
      {kHumanGroup, "position", 2, -3.5, 3.5, false, "human x, y (m)",
       [](const ObsContext& c, double* r) { r[0] = H(c).position[0], r[1] = H(c).position[1]; }},
      {kHumanGroup, "velocity", 2, -3, 3, false, "human vx, vy (m/s)",
       [](const ObsContext& c, double* r) { r[0] = H(c).velocity[0], r[1] = H(c).velocity[1]; }},
      {kHumanGroup, "target_zone", kZoneWidth, 0, 1, false,
       "one-hot destination: feeder A, slot L, slot R, feeder B, shelf, box stack, desk",
       [](const ObsContext& c, double* r) { OneHot(H(c).target_zone(), kZoneWidth, r); }},
      {kHumanGroup, "activity", kTaskWidth, 0, 1, false,
       "one-hot task: restock A, restock B, close lid L, close lid R, bring box L, bring box R, "
       "desk",
       [](const ObsContext& c, double* r) { OneHot(H(c).task, kTaskWidth, r); }},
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
  return fields;
}

// seed mode: the published reference's (the thesis's) view of the human: the oracle's fields
// without the task and the time left in it (walking, separation and dx_to_robot stay: functions
// of the position, target and robot pose the thesis observed)
// (built on first use: other translation units may ask during their static initialization)
const std::vector<ObsField>& SeedHuman() {
  static const std::vector<ObsField> fields = [] {
    std::vector<ObsField> out;
    for (const ObsField& f : OracleHuman()) {
      if (std::strcmp(f.name, "activity") != 0 && std::strcmp(f.name, "task_time_left") != 0) {
        out.push_back(f);
      }
    }
    return out;
  }();
  return fields;
}

// tracked mode: what a tracker and goal inference give (no FSM internals)
const TrackerView& T(const ObsContext& c) { return *c.tracker; }
const IntentEstimate& I(const ObsContext& c) { return *c.intent; }
// (built on first use: other translation units may ask during their static initialization)
const std::vector<ObsField>& TrackedHuman() {
  static const std::vector<ObsField> fields = {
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
      {kIntentGroup, "zone_posterior", kZoneWidth, 0, 1, false,
       "goal inference: posterior over the human's target zone (zones as in target_zone)",
       [](const ObsContext& c, double* r) {
         for (int z = 0; z < kZoneWidth; ++z) r[z] = I(c).belief[z];
       }},
      {kIntentGroup, "standing", 1, 0, 1, false, "the human is taken to work at a zone",
       [](const ObsContext& c, double* r) { r[0] = I(c).standing_zone != kZoneNone; }},
      {kIntentGroup, "arrive_s", 1, 0, 30, true,
       "expected seconds until the human reaches its target",
       [](const ObsContext& c, double* r) { r[0] = I(c).arrive_s; }},
      {kIntentGroup, "leave_s", 1, 0, 120, true,
       "expected seconds until the human leaves its target",
       [](const ObsContext& c, double* r) { r[0] = I(c).leave_s; }},
      {kIntentGroup, "next_zone_posterior", kZoneWidth, 0, 1, false,
       "goal inference: posterior over the zone the human goes to after its target (the line "
       "state's prior after each zone, weighted by the target posterior)",
       [](const ObsContext& c, double* r) {
         for (int z = 0; z < kZoneWidth; ++z) r[z] = I(c).next[z];
       }},
      {kIntentGroup, "standing_s", 1, 0, 120, true,
       "seconds the human has worked at the zone it is taken to work at (0 while walking)",
       [](const ObsContext& c, double* r) { r[0] = I(c).standing_s; }},
  };
  return fields;
}

// the fields every mode shares after the human's: time, SSM
// (built on first use: other translation units may ask during their static initialization)
const std::vector<ObsField>& TailFields() {
  static const std::vector<ObsField> fields = {
      {"time", "elapsed", 1, 0, 1, false, "simulated time over the episode time limit",
       [](const ObsContext& c, double* r) {
         r[0] = std::min(1.0, c.twin->time() / (60 * c.twin->config().env.time_limit_min));
       }},
      {"time", "last_action", kActionWidth, 0, 1, false,
       "one-hot last action (zeros before the first)",
       [](const ObsContext& c, double* r) { OneHot(c.last_action, kActionWidth, r); }},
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
  return fields;
}

std::vector<ObsField> Concat(std::initializer_list<const std::vector<ObsField>*> parts) {
  std::vector<ObsField> out;
  for (const auto* p : parts) out.insert(out.end(), p->begin(), p->end());
  return out;
}

int SizeOf(const std::vector<ObsField>& table) {
  int n = 0;
  for (const ObsField& f : table) n += f.size;
  return n;
}

// the largest observation of any mode
constexpr int kMaxObsDim = 128;

// one perception mode's layout: its table and the number of floats in it
struct Layout {
  PerceptionMode mode;
  std::vector<ObsField> fields;
  int dim;
};

// the layout of `mode` (built on first use, as the tables it joins)
const Layout& LayoutOf(PerceptionMode mode) {
  static const std::array<Layout, 3> layouts = [] {
    auto make = [](PerceptionMode m, const std::vector<ObsField>& human) {
      Layout l{m, Concat({&CellFields(), &human, &TailFields()}), 0};
      l.dim = SizeOf(l.fields);
      return l;
    };
    return std::array<Layout, 3>{make(PerceptionMode::kOracle, OracleHuman()),
                                 make(PerceptionMode::kTracked, TrackedHuman()),
                                 make(PerceptionMode::kSeed, SeedHuman())};
  }();
  for (const Layout& l : layouts) {
    if (l.mode == mode) return l;
  }
  throw std::logic_error("observation: unknown perception mode");
}

}  // namespace

const std::vector<ObsField>& ObservationTable(PerceptionMode mode) { return LayoutOf(mode).fields; }

int ObsDim(PerceptionMode mode) { return LayoutOf(mode).dim; }

bool IsPerceived(PerceptionMode mode, const ObsField& f) {
  return mode == PerceptionMode::kTracked &&
         (std::strcmp(f.group, kHumanGroup) == 0 || std::strcmp(f.group, kIntentGroup) == 0);
}

void FillGroup(const ObsContext& context, const char* group, double* raw) {
  int k = 0;
  for (const ObsField& f : ObservationTable(context.mode)) {
    if (std::strcmp(f.group, group) == 0) f.fill(context, raw + k);
    k += f.size;
  }
}

int FieldOffset(PerceptionMode mode, const char* name) {
  int k = 0;
  for (const ObsField& f : ObservationTable(mode)) {
    if (std::strcmp(f.name, name) == 0) return k;
    k += f.size;
  }
  return -1;
}

Observation NormalizeObservation(PerceptionMode mode, const double* raw) {
  Observation obs(ObsDim(mode));
  int k = 0;
  for (const ObsField& f : ObservationTable(mode)) {
    for (int i = 0; i < f.size; ++i, ++k) obs[k] = NormalizeObsValue(f, raw[k]);
  }
  return obs;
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
  double raw[kMaxObsDim];
  const std::vector<ObsField>& table = ObservationTable(context.mode);
  const int dim = ObsDim(context.mode);
  if (dim > kMaxObsDim) throw std::logic_error("BuildObservation: raise kMaxObsDim");
  if (!context.twin || !context.line || !context.process) {
    throw std::invalid_argument("BuildObservation: needs the twin, the line and its capacities");
  }
  if (context.mode == PerceptionMode::kTracked && (!context.tracker || !context.intent)) {
    throw std::invalid_argument("BuildObservation: tracked mode needs the tracker and intent");
  }
  int k = 0;
  for (const ObsField& f : table) {
    f.fill(context, raw + k);
    for (int i = 0; i < f.size; ++i, ++k) out[k] = NormalizeObsValue(f, raw[k]);
  }
  if (raw_out) std::copy(raw, raw + dim, raw_out);
}

std::string ObservationTableMarkdown(PerceptionMode mode) {
  std::ostringstream s;
  s << "| offset | group | name | size | raw range (maps to [-1, 1]) | meaning |\n";
  s << "|---|---|---|---|---|---|\n";
  int k = 0;
  for (const ObsField& f : ObservationTable(mode)) {
    s << "| " << k << " | " << f.group << " | `" << f.name << "` | " << f.size << " | [" << f.lo
      << ", " << f.hi << "]" << (f.clipped ? " clipped" : "") << " | " << f.doc << " |\n";
    k += f.size;
  }
  return s.str();
}

}  // namespace hrc
