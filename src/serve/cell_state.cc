#include "hrc/serve/cell_state.h"

#include <cmath>
#include <cstring>
#include <functional>

#include "hrc/eval/eval.h"
#include "hrc/twin/layout.h"

namespace hrc {
namespace {

// how far past its range an unclipped value may be (float round-off of the twin's own values)
constexpr double kRangeSlack = 1e-9;
// how far from a whole count a count may be (a fill fraction times its capacity)
constexpr double kCountSlack = 1e-6;

std::string Number(double v) { return FormatSignificant(v, 6); }

bool IsLine(const ObsField& f) { return std::strcmp(f.group, kLineGroup) == 0; }

// reads the fields of mode's table that `sent` selects from the object `state` (named `where`)
// into `raw` at their offsets; every selected field is required, nothing else is accepted
void ReadFields(PerceptionMode mode, const nlohmann::json& state, const std::string& where,
                const std::function<bool(const ObsField&)>& sent, const std::string& listing,
                double* raw) {
  if (!state.is_object()) {
    throw RequestError(422, "field '" + where + "': expected an object of observation fields");
  }
  const std::vector<ObsField>& table = ObservationTable(mode);
  for (const auto& item : state.items()) {
    const ObsField* field = nullptr;
    for (const ObsField& f : table) {
      if (item.key() == f.name) field = &f;
    }
    const std::string name = "field '" + where + "." + item.key() + "'";
    if (field && IsPerceived(mode, *field) && !sent(*field)) {
      throw RequestError(422, name + ": perceived, filled by the server from the session's " +
                                  "measurements (POST /v1/track); do not send it");
    }
    if (!field || !sent(*field)) {
      throw RequestError(422, name + ": unknown (" + listing + ")");
    }
  }
  int k = 0;
  for (const ObsField& f : table) {
    if (!sent(f)) {
      k += f.size;
      continue;
    }
    const std::string name = where + "." + f.name;
    const auto it = state.find(f.name);
    if (it == state.end()) throw RequestError(422, "field '" + name + "': missing");
    const nlohmann::json& v = *it;
    if (!v.is_array() || static_cast<int>(v.size()) != f.size) {
      throw RequestError(
          422, "field '" + name + "': expected a list of " + std::to_string(f.size) + " number(s)");
    }
    for (int i = 0; i < f.size; ++i, ++k) {
      const std::string at = name + "[" + std::to_string(i) + "]";
      if (!v[i].is_number()) throw RequestError(422, "field '" + at + "': expected a number");
      const double x = v[i].get<double>();
      if (!std::isfinite(x)) throw RequestError(422, "field '" + at + "': not a finite number");
      const double slack = kRangeSlack * (f.hi - f.lo);
      if (!f.clipped && (x < f.lo - slack || x > f.hi + slack)) {
        throw RequestError(422, "field '" + at + "' = " + Number(x) + ": outside its range [" +
                                    Number(f.lo) + ", " + Number(f.hi) + "]");
      }
      raw[k] = x;
    }
  }
}

// the whole count `scale * raw[offset + i]` of field `name`, within [0, max]
int Count(PerceptionMode mode, const double* raw, const char* name, int i, double scale, int max,
          const std::string& where) {
  const double x = raw[FieldOffset(mode, name) + i];
  const double n = std::round(x * scale);
  const std::string at = "field '" + where + "." + name + "[" + std::to_string(i) + "]' = ";
  if (std::abs(x * scale - n) > kCountSlack) {
    throw RequestError(422, at + Number(x) +
                                (scale == 1 ? ": expected a whole number"
                                            : ": expected a multiple of 1/" + Number(scale)));
  }
  if (n < 0 || n > max) {
    throw RequestError(422, at + Number(x) + ": more than the capacity " + std::to_string(max));
  }
  return static_cast<int>(n);
}

}  // namespace

nlohmann::json CellStateToJson(PerceptionMode mode, const double* raw) {
  nlohmann::json state = nlohmann::json::object();
  int k = 0;
  for (const ObsField& f : ObservationTable(mode)) {
    if (IsPerceived(mode, f)) {
      k += f.size;
      continue;
    }
    nlohmann::json values = nlohmann::json::array();
    for (int i = 0; i < f.size; ++i) values.push_back(raw[k++]);
    state[f.name] = std::move(values);
  }
  return state;
}

nlohmann::json ActRequest(const Env& env, const ActionMask& mask) {
  const PerceptionMode mode = env.twin().config().perception.mode;
  std::vector<double> raw(ObsDim(mode));
  std::vector<float> obs(raw.size());
  env.Observe(obs.data(), raw.data());
  nlohmann::json m = nlohmann::json::array();
  for (bool v : mask) m.push_back(v);
  return {{"state", CellStateToJson(mode, raw.data())}, {"action_mask", m}};
}

std::vector<double> RawFromCellState(PerceptionMode mode, const nlohmann::json& state) {
  std::vector<double> raw(ObsDim(mode), 0.0);
  ReadFields(
      mode, state, "state", [mode](const ObsField& f) { return !IsPerceived(mode, f); },
      "GET /v1/schema lists the fields of layout '" + ObservationLayoutName(mode) + "'",
      raw.data());
  return raw;
}

Observation ObservationFromCellState(PerceptionMode mode, const nlohmann::json& state,
                                     const PerceivedHuman* perceived) {
  return ObservationFromRaw(mode, RawFromCellState(mode, state), perceived);
}

Observation ObservationFromRaw(PerceptionMode mode, std::vector<double> raw,
                               const PerceivedHuman* perceived) {
  if (mode == PerceptionMode::kTracked) {
    if (!perceived) throw std::logic_error("ObservationFromRaw: tracked mode needs perceived");
    ObsContext c;
    c.mode = mode;
    c.tracker = &perceived->view;
    c.intent = &perceived->intent;
    c.rail_x = raw[FieldOffset(mode, "rail_position")];
    FillGroup(c, kHumanGroup, raw.data());
    FillGroup(c, kIntentGroup, raw.data());
  }
  return NormalizeObservation(mode, raw.data());
}

nlohmann::json LineToJson(const ProcessState& line, const ProcessConfig& process) {
  // the line group is the same in every layout
  const PerceptionMode mode = PerceptionMode::kOracle;
  ObsContext c;
  c.line = &line;
  c.process = &process;
  std::vector<double> raw(ObsDim(mode), 0.0);
  FillGroup(c, kLineGroup, raw.data());
  nlohmann::json out = nlohmann::json::object();
  int k = 0;
  for (const ObsField& f : ObservationTable(mode)) {
    if (IsLine(f)) out[f.name] = std::vector<double>(raw.begin() + k, raw.begin() + k + f.size);
    k += f.size;
  }
  return out;
}

ProcessState LineFromJson(const nlohmann::json& line, const ProcessConfig& process,
                          const std::string& where) {
  const PerceptionMode mode = PerceptionMode::kOracle;
  std::vector<double> raw(ObsDim(mode), 0.0);
  std::string names;
  for (const ObsField& f : ObservationTable(mode)) {
    if (IsLine(f)) names += (names.empty() ? "" : ", ") + std::string(f.name);
  }
  ReadFields(mode, line, where, IsLine, "the line fields: " + names, raw.data());
  return LineFromRaw(mode, raw.data(), process, where);
}

ProcessState LineFromRaw(PerceptionMode mode, const double* raw, const ProcessConfig& process,
                         const std::string& where) {
  ProcessState s;
  for (int i = 0; i < 2; ++i) {
    s.feeder[i] = Count(mode, raw, "feeder_level", i, 1, process.feeder_capacity, where);
    BoxSlot& b = s.slot[i];
    b.present = Count(mode, raw, "slot_present", i, 1, 1, where) == 1;
    b.fill = Count(mode, raw, "slot_fill", i, process.box_capacity, process.box_capacity, where);
    b.closed = Count(mode, raw, "slot_closed", i, 1, 1, where) == 1;
    const bool a = Count(mode, raw, "slot_type_a", i, 1, 1, where) == 1;
    const bool t = Count(mode, raw, "slot_type_b", i, 1, 1, where) == 1;
    if (a && t) {
      throw RequestError(422, "field '" + where + ".slot_type_a[" + std::to_string(i) +
                                  "]': a box holds type A or type B, not both");
    }
    if (a) b.type = kTypeA;
    if (t) b.type = kTypeB;
    s.crate[i] =
        Count(mode, raw, "crate_fill", i, process.crate_capacity, process.crate_capacity, where);
  }
  return s;
}

ActionMask ActionMaskFromJson(const nlohmann::json& mask) {
  if (!mask.is_array() || mask.size() != static_cast<size_t>(kNumActions)) {
    throw RequestError(422, "field 'action_mask': expected a list of " +
                                std::to_string(kNumActions) + " booleans (one per action, " +
                                "GET /v1/schema)");
  }
  ActionMask m{};
  bool any = false;
  for (int a = 0; a < kNumActions; ++a) {
    const nlohmann::json& v = mask[a];
    if (v.is_boolean()) {
      m[a] = v.get<bool>();
    } else if (v.is_number_integer() && (v.get<int>() == 0 || v.get<int>() == 1)) {
      m[a] = v.get<int>() == 1;
    } else {
      throw RequestError(
          422, "field 'action_mask[" + std::to_string(a) + "]': expected true/false or 0/1");
    }
    any = any || m[a];
  }
  if (!any) throw RequestError(422, "field 'action_mask': no valid action");
  return m;
}

nlohmann::json CellStateSchema(PerceptionMode mode) {
  nlohmann::json fields = nlohmann::json::array(), perceived = nlohmann::json::array();
  for (const ObsField& f : ObservationTable(mode)) {
    nlohmann::json field = {{"name", f.name}, {"group", f.group}, {"size", f.size},
                            {"min", f.lo},    {"max", f.hi},      {"clipped", f.clipped},
                            {"doc", f.doc}};
    (IsPerceived(mode, f) ? perceived : fields).push_back(std::move(field));
  }
  nlohmann::json actions = nlohmann::json::array();
  for (int a = 0; a < kNumActions; ++a) actions.push_back(ActionName(a));
  nlohmann::json schema = {
      {"layout", ObservationLayoutName(mode)}, {"fields", fields}, {"actions", actions}};
  if (mode == PerceptionMode::kTracked) {
    schema["perceived"] = perceived;
    nlohmann::json zones = nlohmann::json::array();
    for (const PlaceInfo& z : HumanZoneTable()) zones.push_back(z.name);
    schema["track"] = {
        {"session", "the cell's name, 1 to 64 characters (POST /v1/act names it too)"},
        {"start", "optional, (re)starts the session: {t (s), position [x, y] (m, exact), line}"},
        {"ticks",
         "optional, oldest first, one per control tick: {t (s), arrived: [{t (s, when taken), "
         "position [x, y] (m)}], line (only when it changed)}"},
        {"line", "the line fields of the cell state (group 'line'), whole counts and flags"},
        {"end", "optional true: forget the session after this request"},
        {"zones", zones}};
  }
  return schema;
}

}  // namespace hrc
