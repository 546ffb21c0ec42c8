#include "hrc/twin/cell.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "default_cell_yaml.h"
#include "hrc/base/text.h"
#include "hrc/twin/stopping.h"

namespace hrc {

const char* DefaultCellYaml() { return kDefaultCellYaml; }

const char* EffectTimingName(EffectTiming t) {
  switch (t) {
    case EffectTiming::kStart:
      return "start";
    case EffectTiming::kDuring:
      return "during";
    case EffectTiming::kEnd:
      break;
  }
  return "end";
}

namespace {

std::string Fnv1a(const std::string& text) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

// reads one description; a friend of Cell that fills its rows
class CellReader {
 public:
  CellReader(const std::string& source, const std::string& dir) : source_(source), dir_(dir) {
    cell_.reset(new Cell());
    cell_->source_ = source;
  }

  std::shared_ptr<const Cell> Read(const std::string& text) {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw CellError(source_ + ":" + std::to_string(e.mark.line + 1) +
                      ": malformed YAML: " + e.msg);
    }
    if (!root.IsMap()) throw CellError(source_ + ":1: a cell description is a mapping");
    Keys(root, "the description",
         {"cell", "mjcf", "parameters", "parts", "tools", "stations", "zones", "sources",
          "containers", "counters", "actions", "human", "order", "observation", "display"});
    Cell& c = *cell_;
    // the digest of what the description says (comments and layout aside)
    c.digest_ = Fnv1a(YAML::Dump(root));
    c.name_ = Text(Need(root, "cell", "the description"), "cell");
    if (root["mjcf"]) {
      const std::string m = Text(root["mjcf"], "mjcf");
      c.mjcf_ = (m.empty() || m[0] == '/' || dir_.empty()) ? m : dir_ + "/" + m;
    }
    // the state: the mounted tool, then the rows that declare fluents
    AddFluent("tool", 0, "0", "0", "0");
    ReadParameters(root["parameters"]);
    ReadNames(Need(root, "parts", "the description"), "parts", &c.parts_);
    ReadTools(Need(root, "tools", "the description"));
    ReadSites(Need(root, "stations", "the description"), "stations", &c.stations_, kMaxStations);
    ReadSites(Need(root, "zones", "the description"), "zones", &c.zones_, kMaxZones);
    fluents_[0].hi = Parse(std::to_string(c.tools_.size() - 1), 0);
    ReadSources(root["sources"]);
    ReadContainers(root["containers"]);
    ReadCounters(root["counters"]);
    if (c.fluents_.size() > static_cast<size_t>(kMaxFluents)) {
      throw CellError(At(root) + ": the line has " + std::to_string(c.fluents_.size()) +
                      " state variables; a cell may have at most " + std::to_string(kMaxFluents));
    }
    ReadActions(Need(root, "actions", "the description"));
    ReadHuman(Need(root, "human", "the description"));
    ReadOrder(Need(root, "order", "the description"));
    ReadObservation(root["observation"]);
    ReadDisplay(root["display"]);
    CheckTools();
    CheckSources();
    c.fluents_ = fluents_;
    return cell_;
  }

 private:
  // messages
  std::string At(const YAML::Node& n) const {
    return source_ + ":" + std::to_string(n.Mark().line + 1);
  }
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& what) const {
    throw CellError(At(n) + ": " + what);
  }
  const YAML::Node Need(const YAML::Node& map, const char* key, const std::string& in) const {
    const YAML::Node n = map[key];
    if (!n) Fail(map, in + " needs '" + key + "'");
    return n;
  }
  void Keys(const YAML::Node& map, const std::string& in, std::initializer_list<const char*> ok) {
    if (!map.IsMap()) Fail(map, in + " must be a mapping");
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      if (!seen.insert(k).second) Fail(kv.first, in + ": key '" + k + "' given twice");
      if (std::find_if(ok.begin(), ok.end(), [&](const char* o) { return k == o; }) == ok.end()) {
        std::string list;
        for (const char* o : ok) list += (list.empty() ? "" : ", ") + std::string(o);
        Fail(kv.first,
             in + ": unknown key '" + PrintableLine(k, 80) + "' (accepted: " + list + ")");
      }
    }
  }
  std::string Text(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) Fail(n, "'" + what + "' must be a name or a number");
    return n.as<std::string>();
  }
  double Number(const YAML::Node& n, const std::string& what) const {
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(n, "'" + what + "' must be a number");
    }
    return v;
  }
  bool Flag(const YAML::Node& map, const char* key) const {
    const YAML::Node n = map[key];
    if (!n) return false;
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(n, std::string("'") + key + "' must be true or false");
    }
  }
  int Line(const YAML::Node& n) const { return n.Mark().line + 1; }

  // a new name in the expression namespace
  void Claim(const YAML::Node& at, const std::string& name, const std::string& kind) {
    if (name.empty()) Fail(at, "a " + kind + " needs a name");
    if (name == "none" || name == "max" || name == "min") {
      Fail(at, kind + " '" + name + "': the name is reserved");
    }
    auto it = names_.find(name);
    if (it != names_.end()) {
      Fail(at, kind + " '" + name + "': the name is taken (a " + it->second + " at " +
                   claimed_at_[name] + ")");
    }
    names_[name] = kind;
    claimed_at_[name] = At(at);
  }

  ExprName Lookup(const std::string& name) const {
    ExprName n;
    if (name == "none") return {ExprName::kConstant, 0, -1};
    for (size_t i = 0; i < fluents_.size(); ++i) {
      if (fluents_[i].name == name) return {ExprName::kFluent, static_cast<int>(i), 0};
    }
    const Cell& c = *cell_;
    for (size_t i = 0; i < c.parameters_.size(); ++i) {
      if (c.parameters_[i].name == name) return {ExprName::kParameter, static_cast<int>(i), 0};
    }
    for (size_t i = 0; i < c.parts_.size(); ++i) {
      if (c.parts_[i].name == name) return {ExprName::kConstant, 0, static_cast<double>(i)};
    }
    for (size_t i = 0; i < c.tools_.size(); ++i) {
      if (c.tools_[i].name == name) return {ExprName::kConstant, 0, static_cast<double>(i)};
    }
    return n;
  }
  // an expression of the description; fluents only where `state` allows
  Expr Parse(const std::string& text, int line, bool state = true) const {
    try {
      Expr e = Expr::Parse(text, [&](const std::string& name) {
        ExprName n = Lookup(name);
        if (n.kind == ExprName::kFluent && !state) {
          throw ExprError("'" + text + "': '" + name +
                          "' is the line's state, which a number here " +
                          "may not read (parameters and literals only)");
        }
        return n;
      });
      return e;
    } catch (const ExprError& e) {
      throw CellError(source_ + ":" + std::to_string(line) + ": " + e.what());
    }
  }
  Expr ParseNode(const YAML::Node& n, const std::string& what, bool state = true) const {
    return Parse(Text(n, what), Line(n), state);
  }
  std::vector<Expr> Conditions(const YAML::Node& n, const std::string& what) const {
    std::vector<Expr> out;
    if (!n) return out;
    if (!n.IsSequence()) Fail(n, "'" + what + "' must be a list of conditions");
    for (const auto& c : n) out.push_back(ParseNode(c, what));
    return out;
  }

  void AddFluent(const std::string& name, int line, const std::string& initial,
                 const std::string& lo, const std::string& hi) {
    FluentDef f;
    f.name = name;
    f.line = line;
    fluents_.push_back(f);  // first, so that its bounds may not name it
    fluents_.back().initial = Parse(initial, line, false);
    fluents_.back().lo = Parse(lo, line, false);
    fluents_.back().hi = Parse(hi, line, false);
  }
  void AddFluent(const YAML::Node& at, const std::string& name, const std::string& initial,
                 const std::string& lo, const std::string& hi) {
    Claim(at, name, "state variable");
    AddFluent(name, Line(at), initial, lo, hi);
  }

  void ReadParameters(const YAML::Node& list) {
    if (!list) return;
    if (!list.IsSequence()) Fail(list, "'parameters' must be a list");
    for (const auto& row : list) {
      Keys(row, "a parameter", {"name", "key", "value", "range"});
      ParameterDef p;
      p.name = Text(Need(row, "name", "a parameter"), "name");
      p.line = Line(row);
      Claim(row, p.name, "parameter");
      if (row["key"]) {
        p.key = Text(row["key"], "key");
        double v = 0;
        if (!ConfigNumber(Config(), p.key, &v)) {
          Fail(row["key"], "parameter '" + p.name + "': '" + p.key +
                               "' is not a numeric configuration key (hrc_train --list-keys)");
        }
        if (row["value"]) Fail(row, "parameter '" + p.name + "': give 'key' or 'value', not both");
      } else {
        p.value = Number(Need(row, "value", "parameter '" + p.name + "'"), "value");
      }
      if (const YAML::Node r = row["range"]) {
        if (!r.IsSequence() || r.size() != 2) Fail(r, "'range' is [MIN, MAX]");
        p.min = Number(r[0], "range");
        p.max = Number(r[1], "range");
        if (!(p.min <= p.value && p.value <= p.max) && p.key.empty()) {
          Fail(r, "parameter '" + p.name + "': its value lies outside its range");
        }
      }
      cell_->parameters_.push_back(p);
    }
  }

  void ReadNames(const YAML::Node& list, const char* what, std::vector<PartDef>* out) {
    if (!list.IsSequence() || list.size() == 0)
      Fail(list, std::string("'") + what + "' must be a list of names");
    for (const auto& n : list) {
      PartDef p{Text(n, what), Line(n)};
      Claim(n, p.name, "part");
      out->push_back(p);
    }
  }

  void ReadTools(const YAML::Node& list) {
    if (!list.IsSequence() || list.size() == 0) Fail(list, "'tools' must be a list of tools");
    for (const auto& row : list) {
      Keys(row, "a tool", {"name", "geom", "rack"});
      ToolDef t;
      t.name = Text(Need(row, "name", "a tool"), "name");
      t.geom = Text(Need(row, "geom", "tool '" + t.name + "'"), "geom");
      if (row["rack"]) t.rack = Text(row["rack"], "rack");
      t.line = Line(row);
      Claim(row, t.name, "tool");
      cell_->tools_.push_back(t);
    }
    if (cell_->tools_.size() > static_cast<size_t>(kMaxTools)) {
      Fail(list, "a cell may have at most " + std::to_string(kMaxTools) + " tools");
    }
  }

  void ReadSites(const YAML::Node& list, const std::string& what, std::vector<SiteDef>* out,
                 int most) {
    if (!list.IsSequence() || list.size() == 0) Fail(list, "'" + what + "' must be a list");
    std::set<std::string> names;
    for (const auto& row : list) {
      Keys(row, "a row of '" + what + "'", {"name", "site", "label", "bench"});
      SiteDef s;
      s.name = Text(Need(row, "name", what), "name");
      s.site = Text(Need(row, "site", what + " '" + s.name + "'"), "site");
      s.label = row["label"] ? Text(row["label"], "label") : s.name;
      s.bench = Flag(row, "bench");
      s.line = Line(row);
      if (!names.insert(s.name).second) Fail(row, what + ": '" + s.name + "' is given twice");
      out->push_back(s);
    }
    if (static_cast<int>(out->size()) > most) {
      Fail(list, "a cell may have at most " + std::to_string(most) + " " + what);
    }
  }

  void ReadSources(const YAML::Node& list) {
    if (!list) return;
    if (!list.IsSequence()) Fail(list, "'sources' must be a list");
    for (const auto& row : list) {
      Keys(row, "a source", {"name", "part", "capacity", "initial", "refilled_by"});
      SourceDef s;
      s.name = Text(Need(row, "name", "a source"), "name");
      const std::string where = "source '" + s.name + "'";
      const std::string part = Text(Need(row, "part", where), "part");
      s.part = PartIndex(part);
      if (s.part < 0) Fail(row["part"], where + ": unknown part '" + part + "'");
      const std::string cap = Text(Need(row, "capacity", where), "capacity");
      const std::string initial = row["initial"] ? Text(row["initial"], "initial") : cap;
      s.refilled_by = row["refilled_by"] ? Text(row["refilled_by"], "refilled_by") : "";
      s.line = Line(row);
      Claim(row, s.name, "source");
      s.fluent = static_cast<int>(fluents_.size());
      AddFluent(s.name + ".level", s.line, initial, "0", cap);
      cell_->sources_.push_back(s);
    }
  }

  int PartIndex(const std::string& name) const {
    for (size_t i = 0; i < cell_->parts_.size(); ++i) {
      if (cell_->parts_[i].name == name) return static_cast<int>(i);
    }
    return -1;
  }

  void ReadContainers(const YAML::Node& list) {
    if (!list) return;
    if (!list.IsSequence()) Fail(list, "'containers' must be a list");
    for (const auto& row : list) {
      Keys(row, "a container",
           {"name", "holds", "capacity", "present", "single_type", "lid", "away", "per_part",
            "flags"});
      ContainerDef k;
      k.name = Text(Need(row, "name", "a container"), "name");
      const std::string where = "container '" + k.name + "'";
      const YAML::Node holds = Need(row, "holds", where);
      if (!holds.IsSequence() || holds.size() == 0) Fail(holds, where + ": 'holds' is a list");
      for (const auto& h : holds) {
        const std::string n = Text(h, "holds");
        const bool container = std::any_of(cell_->containers_.begin(), cell_->containers_.end(),
                                           [&](const ContainerDef& c) { return c.name == n; });
        if (PartIndex(n) < 0 && !container) {
          Fail(h, where + ": holds '" + n + "', which is neither a part nor a container above");
        }
        k.holds.push_back(n);
      }
      const std::string cap = Text(Need(row, "capacity", where), "capacity");
      k.line = Line(row);
      Claim(row, k.name, "container");
      if (Flag(row, "present")) {
        k.present = static_cast<int>(fluents_.size());
        AddFluent(row, k.name + ".present", "1", "0", "1");
      }
      k.fill = static_cast<int>(fluents_.size());
      AddFluent(row, k.name + ".fill", "0", "0", cap);
      if (Flag(row, "single_type")) {
        k.type = static_cast<int>(fluents_.size());
        AddFluent(row, k.name + ".type", "-1", "-1",
                  std::to_string(static_cast<int>(cell_->parts_.size()) - 1));
      }
      if (Flag(row, "lid")) {
        k.closed = static_cast<int>(fluents_.size());
        AddFluent(row, k.name + ".closed", "0", "0", "1");
      }
      if (Flag(row, "away")) AddFluent(row, k.name + ".away", "0", "0", "1");
      // a count of each part it holds (a kit of several parts)
      if (Flag(row, "per_part")) {
        for (const std::string& h : k.holds) {
          if (PartIndex(h) >= 0) AddFluent(row, k.name + "." + h, "0", "0", cap);
        }
      }
      // flags of its own (0 or 1), e.g. inspected
      if (const YAML::Node flags = row["flags"]) {
        if (!flags.IsSequence()) Fail(flags, where + ": 'flags' is a list of names");
        for (const auto& f : flags) AddFluent(f, k.name + "." + Text(f, "flags"), "0", "0", "1");
      }
      cell_->containers_.push_back(k);
    }
  }

  void ReadCounters(const YAML::Node& list) {
    if (!list) return;
    if (!list.IsSequence()) Fail(list, "'counters' must be a list");
    for (const auto& row : list) {
      Keys(row, "a counter", {"name", "max", "initial"});
      const std::string name = Text(Need(row, "name", "a counter"), "name");
      const std::string max = Text(Need(row, "max", "counter '" + name + "'"), "max");
      const std::string initial = row["initial"] ? Text(row["initial"], "initial") : "0";
      AddFluent(row, name, initial, "0", max);
    }
  }

  int Index(const std::vector<SiteDef>& rows, const YAML::Node& n, const std::string& what) {
    const std::string name = Text(n, what);
    for (size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].name == name) return static_cast<int>(i);
    }
    Fail(n, "unknown " + what + " '" + name + "'");
  }
  int ToolIndex(const YAML::Node& n) const {
    const std::string name = Text(n, "tool");
    for (size_t i = 0; i < cell_->tools_.size(); ++i) {
      if (cell_->tools_[i].name == name) return static_cast<int>(i);
    }
    Fail(n, "unknown tool '" + name + "'");
  }

  // "F = E", "F += E", "F -= E"
  Assignment ParseAssignment(const YAML::Node& n) {
    const std::string text = Text(n, "effect");
    size_t op = text.find("+=");
    bool add = true, negate = false;
    size_t len = 2;
    if (op == std::string::npos) {
      op = text.find("-=");
      negate = op != std::string::npos;
    }
    if (op == std::string::npos) {
      op = text.find('=');
      add = false;
      len = 1;
    }
    if (op == std::string::npos) {
      Fail(n, "effect '" + text + "': expected 'NAME = VALUE', 'NAME += VALUE' or 'NAME -= VALUE'");
    }
    const std::string lhs = TrimBlanks(text.substr(0, op));
    const ExprName target = Lookup(lhs);
    if (target.kind != ExprName::kFluent) {
      Fail(n, "effect '" + text + "': '" + lhs + "' is not a state variable");
    }
    if (target.index == 0) {
      Fail(n, "effect '" + text + "': the mounted tool changes only by a visit's 'tool'");
    }
    Assignment a;
    a.fluent = target.index;
    a.add = add;
    const std::string rhs = TrimBlanks(text.substr(op + len));
    a.value = Parse(negate ? "-(" + rhs + ")" : rhs, Line(n));
    if (a.value.Divides())
      Fail(n, "effect '" + text + "': the line's state is whole numbers: no '/'");
    return a;
  }
  std::vector<EffectGroup> Effects(const YAML::Node& n) {
    std::vector<EffectGroup> out;
    if (!n) return out;
    if (!n.IsSequence()) Fail(n, "'effects' must be a list");
    for (const auto& e : n) {
      EffectGroup g;
      g.line = Line(e);
      if (e.IsMap()) {
        Keys(e, "an effect", {"when", "do"});
        g.when = Conditions(e["when"], "when");
        const YAML::Node list = Need(e, "do", "an effect");
        if (!list.IsSequence()) Fail(list, "'do' must be a list of assignments");
        for (const auto& a : list) g.assign.push_back(ParseAssignment(a));
      } else {
        g.assign.push_back(ParseAssignment(e));
      }
      out.push_back(std::move(g));
    }
    return out;
  }

  VisitDef ReadVisit(const YAML::Node& row) {
    Keys(row, "a visit", {"station", "dwell", "primitive", "payload", "tool", "effects"});
    VisitDef v;
    v.line = Line(row);
    v.station = Index(cell_->stations_, Need(row, "station", "a visit"), "station");
    const std::string dwell = row["dwell"] ? Text(row["dwell"], "dwell") : "grasp";
    if (dwell == "grasp") {
      v.dwell = Dwell::kGrasp;
    } else if (dwell == "release") {
      v.dwell = Dwell::kRelease;
    } else if (dwell == "tool_lock") {
      v.dwell = Dwell::kToolLock;
    } else {
      Fail(row["dwell"], "unknown dwell '" + dwell + "' (grasp, release, tool_lock)");
    }
    if (row["tool"]) {
      const std::string t = Text(row["tool"], "tool");
      if (t == "detach") {
        v.tool_op = ToolOp::kDetach;
      } else {
        v.tool_op = ToolOp::kAttach;
        v.tool = ToolIndex(row["tool"]);
      }
    }
    std::string primitive =
        v.dwell == Dwell::kRelease || v.tool_op == ToolOp::kDetach ? "release" : "grasp";
    if (row["primitive"]) primitive = Text(row["primitive"], "primitive");
    if (primitive == "grasp") {
      v.primitive = Primitive::kGrasp;
    } else if (primitive == "release") {
      v.primitive = Primitive::kRelease;
    } else {
      Fail(row["primitive"], "unknown primitive '" + primitive + "' (grasp, release)");
    }
    if (row["payload"]) {
      const std::string p = Text(row["payload"], "payload");
      v.payload = -1;
      for (int i = 0; i < kNumPayloads; ++i) {
        if (p == PayloadName(kPayloads[i])) v.payload = i;
      }
      if (v.payload < 0)
        Fail(row["payload"], "unknown payload '" + p + "' (none, piece, box, crate)");
    }
    v.effects = Effects(row["effects"]);
    return v;
  }

  void ReadActions(const YAML::Node& list) {
    Cell& c = *cell_;
    if (!list.IsSequence() || list.size() == 0) Fail(list, "'actions' must be a list");
    for (const auto& row : list) {
      Keys(row, "an action", {"name", "tool", "role", "productive", "variants"});
      ActionDef a;
      a.name = Text(Need(row, "name", "an action"), "name");
      a.line = Line(row);
      const std::string where = "action '" + a.name + "'";
      if (c.ActionIndex(a.name) >= 0) Fail(row, where + " is given twice");
      const std::string role = row["role"] ? Text(row["role"], "role") : "work";
      if (role == "work") {
        a.role = ActionRole::kWork;
      } else if (role == "tool_change") {
        a.role = ActionRole::kToolChange;
      } else if (role == "wait") {
        a.role = ActionRole::kWait;
      } else {
        Fail(row["role"], where + ": unknown role '" + role + "' (work, tool_change, wait)");
      }
      // work moves the order forward unless it says not (a park pose, an inspection move)
      a.productive = a.role == ActionRole::kWork && (!row["productive"] || Flag(row, "productive"));
      if (row["tool"]) a.tool = ToolIndex(row["tool"]);
      if (a.role == ActionRole::kWait) {
        if (row["variants"]) Fail(row["variants"], where + ": the wait action makes no visits");
        if (c.wait_ >= 0)
          Fail(row,
               where + ": a cell has one wait action ('" + c.actions_[c.wait_].name + "' is one)");
        c.wait_ = static_cast<int>(c.actions_.size());
      } else {
        const YAML::Node vs = Need(row, "variants", where);
        if (!vs.IsSequence() || vs.size() == 0) Fail(vs, where + ": 'variants' is a list");
        for (const auto& vr : vs) {
          Keys(vr, "a variant", {"when", "visits"});
          VariantDef v;
          v.line = Line(vr);
          v.when = Conditions(vr["when"], "when");
          const YAML::Node visits = Need(vr, "visits", where + "'s variant");
          if (!visits.IsSequence() || visits.size() == 0)
            Fail(visits, where + ": 'visits' is a list");
          for (const auto& vis : visits) v.visits.push_back(ReadVisit(vis));
          if (v.visits.size() > static_cast<size_t>(kMaxVisits)) {
            Fail(visits, where + ": at most " + std::to_string(kMaxVisits) + " visits");
          }
          a.variants.push_back(std::move(v));
        }
        if (a.role == ActionRole::kToolChange) {
          if (c.tool_change_ >= 0) Fail(row, where + ": a cell has one tool change action");
          c.tool_change_ = static_cast<int>(c.actions_.size());
        }
      }
      c.actions_.push_back(std::move(a));
    }
    if (c.wait_ < 0) Fail(list, "the actions need one with 'role: wait'");
    if (c.tools_.size() > 1 && c.tool_change_ < 0) {
      Fail(list, "with " + std::to_string(c.tools_.size()) +
                     " tools the actions need one with 'role: tool_change'");
    }
    if (c.actions_.size() > static_cast<size_t>(kMaxActions)) {
      Fail(list, "a cell may have at most " + std::to_string(kMaxActions) + " actions");
    }
  }

  RangeRef ReadRange(const YAML::Node& n, const std::string& what) {
    RangeRef r;
    if (n.IsSequence()) {
      if (n.size() != 2) Fail(n, "'" + what + "' is [MIN, MAX] or a configuration key");
      r.value = {Number(n[0], what), Number(n[1], what)};
      if (!(r.value.min >= 0 && r.value.min <= r.value.max && r.value.max <= 3600)) {
        Fail(n, "'" + what + "': expected 0 <= MIN <= MAX <= 3600");
      }
      return r;
    }
    r.key = Text(n, what);
    double v = 0;
    if (!ConfigNumber(Config(), r.key + ".min", &v)) {
      Fail(n, "'" + what + "': '" + r.key + "' is not a range key (e.g. human.pick_s)");
    }
    return r;
  }

  void ReadHuman(const YAML::Node& h) {
    Cell& c = *cell_;
    Keys(h, "'human'", {"start", "idle_task", "weights", "tasks"});
    c.start_zone_ = Index(c.zones_, Need(h, "start", "'human'"), "zone");
    const YAML::Node weights = Need(h, "weights", "'human'");
    if (!weights.IsSequence() || weights.size() == 0) Fail(weights, "'weights' is a list");
    for (const auto& row : weights) {
      Keys(row, "a weight", {"name", "range"});
      WeightDef w;
      w.name = Text(Need(row, "name", "a weight"), "name");
      w.range = ReadRange(Need(row, "range", "weight '" + w.name + "'"), "range");
      w.line = Line(row);
      for (const WeightDef& o : c.weights_) {
        if (o.name == w.name) Fail(row, "weight '" + w.name + "' is given twice");
      }
      c.weights_.push_back(w);
    }
    const YAML::Node tasks = Need(h, "tasks", "'human'");
    if (!tasks.IsSequence() || tasks.size() == 0) Fail(tasks, "'tasks' is a list");
    for (const auto& row : tasks) {
      Keys(row, "a task", {"name", "weight", "when", "deficit", "legs", "effects", "effects_at"});
      TaskDef t;
      t.name = Text(Need(row, "name", "a task"), "name");
      t.line = Line(row);
      const std::string where = "task '" + t.name + "'";
      if (c.TaskIndex(t.name) >= 0) Fail(row, where + " is given twice");
      const std::string weight = Text(Need(row, "weight", where), "weight");
      t.weight = -1;
      for (size_t i = 0; i < c.weights_.size(); ++i) {
        if (c.weights_[i].name == weight) t.weight = static_cast<int>(i);
      }
      if (t.weight < 0) Fail(row["weight"], where + ": unknown weight '" + weight + "'");
      t.when = Conditions(row["when"], "when");
      if (const YAML::Node d = row["deficit"]) {
        Keys(d, "'deficit'", {"level", "capacity", "boost", "below"});
        t.level = ParseNode(Need(d, "level", "'deficit'"), "level");
        t.capacity = ParseNode(Need(d, "capacity", "'deficit'"), "capacity", false);
        t.boost = d["boost"] ? ParseNode(d["boost"], "boost", false) : Parse("1", Line(d));
        t.below = d["below"] ? ParseNode(d["below"], "below", false) : Parse("-1", Line(d));
      }
      const YAML::Node legs = Need(row, "legs", where);
      if (!legs.IsSequence() || legs.size() == 0) Fail(legs, where + ": 'legs' is a list");
      for (const auto& l : legs) {
        Keys(l, "a leg", {"zone", "work"});
        LegDef leg;
        leg.zone = Index(c.zones_, Need(l, "zone", "a leg"), "zone");
        leg.work = ReadRange(Need(l, "work", "a leg"), "work");
        t.legs.push_back(leg);
      }
      if (t.legs.size() > static_cast<size_t>(kMaxLegs)) {
        Fail(legs, where + ": at most " + std::to_string(kMaxLegs) + " legs");
      }
      t.effects = Effects(row["effects"]);
      if (const YAML::Node at = row["effects_at"]) {
        const std::string name = Text(at, "effects_at");
        bool found = false;
        for (EffectTiming e : {EffectTiming::kEnd, EffectTiming::kStart, EffectTiming::kDuring}) {
          if (name == EffectTimingName(e)) t.effects_at = e, found = true;
        }
        if (!found) {
          Fail(at, where + ": effects_at '" + name + "': accepted end | start | during");
        }
      }
      if (t.effects_at == EffectTiming::kDuring) {
        size_t n = 0;
        for (const EffectGroup& g : t.effects) n += g.assign.size();
        if (n > static_cast<size_t>(kMaxDuring)) {
          Fail(row["effects"], where + ": at most " + std::to_string(kMaxDuring) +
                                   " assignments with effects_at: during");
        }
      }
      c.tasks_.push_back(std::move(t));
    }
    if (c.tasks_.size() > static_cast<size_t>(kMaxTasks)) {
      Fail(tasks, "a cell may have at most " + std::to_string(kMaxTasks) + " tasks");
    }
    const std::string idle = Text(Need(h, "idle_task", "'human'"), "idle_task");
    c.idle_task_ = c.TaskIndex(idle);
    if (c.idle_task_ < 0) Fail(h["idle_task"], "unknown task '" + idle + "'");
  }

  void ReadOrder(const YAML::Node& o) {
    Cell& c = *cell_;
    Keys(o, "'order'", {"complete", "rewards"});
    const YAML::Node complete = Need(o, "complete", "'order'");
    if (!complete.IsSequence() || complete.size() == 0) {
      Fail(complete, "'complete' is a list of conditions");
    }
    c.complete_ = Conditions(complete, "complete");
    c.complete_line_ = Line(complete);
    const YAML::Node rewards = Need(o, "rewards", "'order'");
    if (!rewards.IsSequence()) Fail(rewards, "'rewards' is a list");
    std::set<int> keys;
    for (const auto& row : rewards) {
      Keys(row, "a reward", {"key", "count", "total", "progress"});
      RewardDef r;
      const std::string key = Text(Need(row, "key", "a reward"), "key");
      r.key = -1;
      for (size_t i = 0; i < kRewardKeys.size(); ++i) {
        if (key == kRewardKeys[i]) r.key = static_cast<int>(i);
      }
      if (r.key < 0) Fail(row["key"], "unknown reward key '" + key + "' (piece, box, crate)");
      if (!keys.insert(r.key).second) Fail(row, "reward '" + key + "' is given twice");
      r.count = ParseNode(Need(row, "count", "a reward"), "count");
      r.total = ParseNode(Need(row, "total", "a reward"), "total", false);
      r.progress = Flag(row, "progress");
      r.line = Line(row);
      c.rewards_.push_back(std::move(r));
    }
  }

  void ReadObservation(const YAML::Node& list) {
    if (!list) return;
    if (!list.IsSequence()) Fail(list, "'observation' must be a list");
    std::set<std::string> names;
    for (const auto& row : list) {
      Keys(row, "an observation field", {"group", "name", "values", "range", "doc"});
      ObsRowDef f;
      f.name = Text(Need(row, "name", "an observation field"), "name");
      f.group = Text(Need(row, "group", "field '" + f.name + "'"), "group");
      if (f.group != "line" && f.group != "process") {
        Fail(row["group"], "field '" + f.name + "': group is 'line' or 'process'");
      }
      if (!names.insert(f.name).second) Fail(row, "field '" + f.name + "' is given twice");
      const YAML::Node values = Need(row, "values", "field '" + f.name + "'");
      if (!values.IsSequence() || values.size() == 0) Fail(values, "'values' is a list");
      for (const auto& v : values) f.values.push_back(ParseNode(v, "values"));
      if (const YAML::Node r = row["range"]) {
        if (!r.IsSequence() || r.size() != 2) Fail(r, "'range' is [LO, HI]");
        f.lo = Number(r[0], "range");
        f.hi = Number(r[1], "range");
        if (!(f.lo < f.hi)) Fail(r, "field '" + f.name + "': 'range' needs LO < HI");
      }
      f.doc = row["doc"] ? Text(row["doc"], "doc") : "";
      f.line = Line(row);
      cell_->observation_.push_back(std::move(f));
    }
  }

  void ReadDisplay(const YAML::Node& list) {
    if (!list) return;
    if (!list.IsSequence()) Fail(list, "'display' must be a list");
    for (const auto& row : list) {
      Keys(row, "a display row",
           {"count", "geom", "body", "value", "shown", "colour", "colour_of"});
      DisplayDef d;
      d.line = Line(row);
      if (row["count"]) {
        d.kind = DisplayDef::kCount;
        d.geoms = Text(row["count"], "count");
        d.value = ParseNode(Need(row, "value", "a 'count' row"), "value");
        if (row["shown"]) d.shown = ParseNode(row["shown"], "shown");
        if (row["colour_of"]) {
          for (const auto& g : row["colour_of"]) d.colour_of.push_back(Text(g, "colour_of"));
          d.colour = ParseNode(Need(row, "colour", "a row with 'colour_of'"), "colour");
        }
      } else if (row["geom"] || row["body"]) {
        d.kind = row["geom"] ? DisplayDef::kShown : DisplayDef::kBody;
        d.geoms = Text(row["geom"] ? row["geom"] : row["body"], "geom");
        d.value = ParseNode(Need(row, "shown", "a 'geom' or 'body' row"), "shown");
      } else {
        Fail(row, "a display row names 'count', 'geom' or 'body'");
      }
      cell_->display_.push_back(std::move(d));
    }
  }

  // every tool an action needs is mounted at the start or attached by some visit
  void CheckTools() {
    const Cell& c = *cell_;
    std::vector<bool> mounted(c.tools_.size(), false);
    mounted[c.initial_tool()] = true;
    for (const ActionDef& a : c.actions_) {
      for (const VariantDef& v : a.variants) {
        for (const VisitDef& vis : v.visits) {
          if (vis.tool_op == ToolOp::kAttach) mounted[vis.tool] = true;
        }
      }
    }
    for (const ActionDef& a : c.actions_) {
      if (a.tool >= 0 && !mounted[a.tool]) {
        throw CellError(c.At(a.line) + ": action '" + a.name + "' needs tool '" +
                        c.tools_[a.tool].name + "', which no action mounts (and the cell does " +
                        "not start with it: it starts with '" + c.tools_[c.initial_tool()].name +
                        "')");
      }
    }
  }

  // every part has a source, and every source's refilling task exists
  void CheckSources() {
    const Cell& c = *cell_;
    for (size_t p = 0; p < c.parts_.size(); ++p) {
      const bool has = std::any_of(c.sources_.begin(), c.sources_.end(),
                                   [&](const SourceDef& s) { return s.part == int(p); });
      if (!has) {
        throw CellError(c.At(c.parts_[p].line) + ": part '" + c.parts_[p].name +
                        "' has no source (add a row to 'sources' with part: " + c.parts_[p].name +
                        ")");
      }
    }
    for (const SourceDef& s : c.sources_) {
      if (!s.refilled_by.empty() && c.TaskIndex(s.refilled_by) < 0) {
        throw CellError(c.At(s.line) + ": source '" + s.name + "' is refilled by '" +
                        s.refilled_by + "', which is not a task of 'human'");
      }
    }
  }

  std::string source_, dir_;
  std::shared_ptr<Cell> cell_;
  std::vector<FluentDef> fluents_;  // while reading (Lookup reads it)
  std::map<std::string, std::string> names_, claimed_at_;
};

std::shared_ptr<const Cell> Cell::Parse(const std::string& text, const std::string& source,
                                        const std::string& dir) {
  CellReader reader(source, dir);
  return reader.Read(text);
}

std::shared_ptr<const Cell> Cell::Load(const std::string& path) {
  if (path.empty() || path == "palletizing") return DefaultCell();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CellError(path + ": cannot read the cell description");
  std::ostringstream s;
  s << in.rdbuf();
  const size_t slash = path.rfind('/');
  return Parse(s.str(), path, slash == std::string::npos ? "." : path.substr(0, slash));
}

std::shared_ptr<const Cell> DefaultCell() {
  static const std::shared_ptr<const Cell> cell = [] {
    std::shared_ptr<const Cell> c =
        Cell::Parse(DefaultCellYaml(), "configs/cells/palletizing.yaml", "");
    const_cast<Cell&>(*c).mjcf_.clear();  // the embedded MJCF
    return c;
  }();
  return cell;
}

namespace {

// the index of the row named `name` in `rows` (-1: none)
template <typename Rows>
int RowIndex(const Rows& rows, const std::string& name) {
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

int Cell::ActionIndex(const std::string& name) const { return RowIndex(actions_, name); }
int Cell::ZoneIndex(const std::string& name) const { return RowIndex(zones_, name); }
int Cell::TaskIndex(const std::string& name) const { return RowIndex(tasks_, name); }
int Cell::FluentIndex(const std::string& name) const { return RowIndex(fluents_, name); }
const char* Cell::ActionName(int action) const {
  return action >= 0 && action < num_actions() ? actions_[action].name.c_str() : "?";
}
const char* Cell::TaskName(int task) const {
  return task >= 0 && task < num_tasks() ? tasks_[task].name.c_str() : "?";
}

}  // namespace hrc
