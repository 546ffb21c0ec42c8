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

bool IsLine(const ObsField& f) { return f.group == kLineGroup; }

// reads the fields of mode's table that `sent` selects from the object `state` (named `where`)
// into `raw` at their offsets; every selected field is required, nothing else is accepted
void ReadFields(const Cell& cell, PerceptionMode mode, const nlohmann::json& state,
                const std::string& where, const std::function<bool(const ObsField&)>& sent,
                const std::string& listing, double* raw) {
  if (!state.is_object()) {
    throw RequestError(422, "field '" + where + "': expected an object of observation fields");
  }
  const std::vector<ObsField>& table = ObservationTable(cell, mode);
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

// what a line field's value says of the line state: the variable it reads and how, for the
// value forms a cell state can be read back from (docs/cells.md#observation): the variable
// itself, the variable over a number (a fraction of a capacity), or the variable equal to a
// number (a flag: 1 sets the variable to it)
struct LineValue {
  int fluent = -1;
  double scale = 1;        // the variable is the value times this
  bool indicator = false;  // the value is 1 when the variable equals `equals`
  double equals = 0;
};

// the form of a bound line expression (fluent = -1: none of the forms)
LineValue FormOf(const Expr& e) {
  using Op = Expr::Op;
  const std::vector<Expr::Step>& st = e.steps();
  LineValue v;
  if (st.empty() || st[0].op != Op::kFluent) return v;
  if (st.size() == 1) {
    v.fluent = st[0].index;
    return v;
  }
  // the rest a constant program, then one operator
  const Op last = st.back().op;
  if (last != Op::kDiv && last != Op::kEq) return v;
  std::vector<double> stack;
  for (size_t i = 1; i + 1 < st.size(); ++i) {
    const Expr::Step& s = st[i];
    if (s.op == Op::kConst) {
      stack.push_back(s.value);
    } else if ((s.op == Op::kMul || s.op == Op::kAdd || s.op == Op::kSub || s.op == Op::kMax ||
                s.op == Op::kMin) &&
               stack.size() >= 2) {
      const double b = stack.back();
      stack.pop_back();
      double& a = stack.back();
      a = s.op == Op::kMul   ? a * b
          : s.op == Op::kAdd ? a + b
          : s.op == Op::kSub ? a - b
          : s.op == Op::kMax ? std::max(a, b)
                             : std::min(a, b);
    } else {
      return v;
    }
  }
  if (stack.size() != 1) return v;
  v.fluent = st[0].index;
  if (last == Op::kDiv) {
    v.scale = stack[0];
  } else {
    v.indicator = true;
    v.equals = stack[0];
  }
  return v;
}

}  // namespace

ProcessState LineFromRaw(PerceptionMode mode, const double* raw, const Process& process,
                         const std::string& where) {
  const Cell& cell = process.cell();
  ProcessState s = process.Initial();
  std::vector<std::string> set_by(cell.num_fluents());  // the indicator that set a variable
  int k = 0;
  for (const ObsField& f : ObservationTable(cell, mode)) {
    if (!IsLine(f)) {
      k += f.size;
      continue;
    }
    int row = 0;
    while (cell.observation()[row].name != f.name) ++row;
    for (int i = 0; i < f.size; ++i, ++k) {
      const double x = raw[k];
      const std::string name = f.name + "[" + std::to_string(i) + "]";
      const std::string at = "field '" + where + "." + name + "' = ";
      const LineValue form = FormOf(process.Bind(cell.observation()[row].values[i]));
      if (form.fluent < 0) continue;  // a value that does not say one variable
      const std::string& variable = cell.fluents()[form.fluent].name;
      if (form.indicator) {
        if (x != 0 && x != 1) throw RequestError(422, at + Number(x) + ": expected 0 or 1");
        if (x == 0) continue;
        if (!set_by[form.fluent].empty()) {
          throw RequestError(422, at + "1: '" + variable + "' is already set by " +
                                      set_by[form.fluent] + "; at most one of them is 1");
        }
        set_by[form.fluent] = "'" + where + "." + name + "'";
        s.v[form.fluent] = static_cast<int>(form.equals);
        continue;
      }
      const double n = std::round(x * form.scale);
      if (std::abs(x * form.scale - n) > kCountSlack) {
        throw RequestError(
            422, at + Number(x) +
                     (form.scale == 1 ? ": expected a whole number"
                                      : ": expected a multiple of 1/" + Number(form.scale)));
      }
      if (n < process.lo(form.fluent) || n > process.hi(form.fluent)) {
        throw RequestError(422, at + Number(x) + ": '" + variable + "' would be " + Number(n) +
                                    ", outside its bounds [" +
                                    std::to_string(process.lo(form.fluent)) + ", " +
                                    std::to_string(process.hi(form.fluent)) + "]");
      }
      s.v[form.fluent] = static_cast<int>(n);
    }
  }
  return s;
}

namespace {}  // namespace

nlohmann::json CellStateToJson(const Cell& cell, PerceptionMode mode, const double* raw) {
  nlohmann::json state = nlohmann::json::object();
  int k = 0;
  for (const ObsField& f : ObservationTable(cell, mode)) {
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
  std::vector<double> raw(env.obs_dim());
  std::vector<float> obs(raw.size());
  env.Observe(obs.data(), raw.data());
  nlohmann::json m = nlohmann::json::array();
  for (int a = 0; a < env.num_actions(); ++a) m.push_back(mask[a]);
  return {{"state", CellStateToJson(env.cell(), mode, raw.data())}, {"action_mask", m}};
}

std::vector<double> RawFromCellState(const Cell& cell, PerceptionMode mode,
                                     const nlohmann::json& state) {
  std::vector<double> raw(ObsDim(cell, mode), 0.0);
  ReadFields(
      cell, mode, state, "state", [mode](const ObsField& f) { return !IsPerceived(mode, f); },
      "GET /v1/schema lists the fields of layout '" + ObservationLayoutName(mode) + "'",
      raw.data());
  return raw;
}

Observation ObservationFromCellState(const Process& process, PerceptionMode mode,
                                     const nlohmann::json& state, const PerceivedHuman* perceived) {
  return ObservationFromRaw(process, mode, RawFromCellState(process.cell(), mode, state),
                            perceived);
}

Observation ObservationFromRaw(const Process& process, PerceptionMode mode, std::vector<double> raw,
                               const PerceivedHuman* perceived) {
  const Cell& cell = process.cell();
  if (mode == PerceptionMode::kTracked) {
    if (!perceived) throw std::logic_error("ObservationFromRaw: tracked mode needs perceived");
    ObsContext c;
    c.mode = mode;
    c.process = &process;
    c.tracker = &perceived->view;
    c.intent = &perceived->intent;
    c.rail_x = raw[FieldOffset(cell, mode, "rail_position")];
    FillGroup(c, kHumanGroup, raw.data());
    FillGroup(c, kIntentGroup, raw.data());
  }
  return NormalizeObservation(cell, mode, raw.data());
}

nlohmann::json LineToJson(const ProcessState& line, const Process& process) {
  // the line group is the same in every layout
  const PerceptionMode mode = PerceptionMode::kOracle;
  const Cell& cell = process.cell();
  ObsContext c;
  c.line = &line;
  c.process = &process;
  std::vector<double> raw(ObsDim(cell, mode), 0.0);
  FillGroup(c, kLineGroup, raw.data());
  nlohmann::json out = nlohmann::json::object();
  int k = 0;
  for (const ObsField& f : ObservationTable(cell, mode)) {
    if (IsLine(f)) out[f.name] = std::vector<double>(raw.begin() + k, raw.begin() + k + f.size);
    k += f.size;
  }
  return out;
}

ProcessState LineFromJson(const nlohmann::json& line, const Process& process,
                          const std::string& where) {
  const PerceptionMode mode = PerceptionMode::kOracle;
  const Cell& cell = process.cell();
  std::vector<double> raw(ObsDim(cell, mode), 0.0);
  std::string names;
  for (const ObsField& f : ObservationTable(cell, mode)) {
    if (IsLine(f)) names += (names.empty() ? "" : ", ") + f.name;
  }
  ReadFields(cell, mode, line, where, IsLine, "the line fields: " + names, raw.data());
  return LineFromRaw(mode, raw.data(), process, where);
}

ActionMask ActionMaskFromJson(const nlohmann::json& mask, int num_actions) {
  if (!mask.is_array() || mask.size() != static_cast<size_t>(num_actions)) {
    throw RequestError(422, "field 'action_mask': expected a list of " +
                                std::to_string(num_actions) + " booleans (one per action, " +
                                "GET /v1/schema)");
  }
  ActionMask m{};
  bool any = false;
  for (int a = 0; a < num_actions; ++a) {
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

nlohmann::json CellStateSchema(const Cell& cell, PerceptionMode mode) {
  nlohmann::json fields = nlohmann::json::array(), perceived = nlohmann::json::array();
  for (const ObsField& f : ObservationTable(cell, mode)) {
    nlohmann::json field = {{"name", f.name}, {"group", f.group}, {"size", f.size},
                            {"min", f.lo},    {"max", f.hi},      {"clipped", f.clipped},
                            {"doc", f.doc}};
    (IsPerceived(mode, f) ? perceived : fields).push_back(std::move(field));
  }
  nlohmann::json actions = nlohmann::json::array();
  for (const ActionDef& a : cell.actions()) actions.push_back(a.name);
  nlohmann::json schema = {{"cell", cell.name()},
                           {"layout", ObservationLayoutName(mode)},
                           {"fields", fields},
                           {"actions", actions}};
  if (mode == PerceptionMode::kTracked) {
    schema["perceived"] = perceived;
    nlohmann::json zones = nlohmann::json::array();
    for (const SiteDef& z : cell.zones()) zones.push_back(z.label);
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
