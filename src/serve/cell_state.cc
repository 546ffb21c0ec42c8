#include "hrc/cell_state.h"

#include <cmath>

namespace hrc {
namespace {

// how far past its range an unclipped value may be (float round-off of the twin's own values)
constexpr double kRangeSlack = 1e-9;

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

nlohmann::json CellStateToJson(PerceptionMode mode, const double* raw) {
  nlohmann::json state = nlohmann::json::object();
  int k = 0;
  for (const ObsField& f : ObservationTable(mode)) {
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
  BuildObservation(env.obs_context(), obs.data(), raw.data());
  nlohmann::json m = nlohmann::json::array();
  for (bool v : mask) m.push_back(v);
  return {{"state", CellStateToJson(mode, raw.data())}, {"action_mask", m}};
}

Observation ObservationFromCellState(PerceptionMode mode, const nlohmann::json& state) {
  if (!state.is_object()) {
    throw RequestError(422, "field 'state': expected an object of observation fields");
  }
  const std::vector<ObsField>& table = ObservationTable(mode);
  for (const auto& item : state.items()) {
    bool known = false;
    for (const ObsField& f : table) known = known || item.key() == f.name;
    if (!known) {
      throw RequestError(422, "field 'state." + item.key() + "': unknown (GET /v1/schema lists " +
                                  "the fields of layout '" + ObservationLayoutName(mode) + "')");
    }
  }
  Observation obs(ObsDim(mode));
  int k = 0;
  for (const ObsField& f : table) {
    const std::string name = std::string("state.") + f.name;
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
      obs[k] = NormalizeObsValue(f, x);
    }
  }
  return obs;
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
  nlohmann::json fields = nlohmann::json::array();
  for (const ObsField& f : ObservationTable(mode)) {
    fields.push_back({{"name", f.name},
                      {"group", f.group},
                      {"size", f.size},
                      {"min", f.lo},
                      {"max", f.hi},
                      {"clipped", f.clipped},
                      {"doc", f.doc}});
  }
  nlohmann::json actions = nlohmann::json::array();
  for (int a = 0; a < kNumActions; ++a) actions.push_back(ActionName(a));
  return {{"layout", ObservationLayoutName(mode)}, {"fields", fields}, {"actions", actions}};
}

}  // namespace hrc
