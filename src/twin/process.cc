#include "hrc/twin/process.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hrc {

std::vector<double> BindParameters(const Cell& cell, const ProcessConfig& config,
                                   const HumanConfig& human) {
  Config c;
  c.process = config;
  c.human = human;
  std::vector<double> out;
  for (const ParameterDef& p : cell.parameters()) {
    double v = p.value;
    if (!p.key.empty() && !ConfigNumber(c, p.key, &v)) {
      throw CellError(cell.At(p.line) + ": parameter '" + p.name + "': unknown key '" + p.key +
                      "'");
    }
    const auto set = config.cell_parameters.find(p.name);
    if (set != config.cell_parameters.end()) {
      if (!p.key.empty()) {
        throw CellError("cell." + p.name + ": parameter '" + p.name + "' of cell '" + cell.name() +
                        "' (" + cell.At(p.line) + ") reads key " + p.key + "; set that key");
      }
      v = set->second;
    }
    if (v < p.min || v > p.max) {
      auto num = [](double x) {
        std::ostringstream s;
        s << x;
        return s.str();
      };
      throw CellError("cell." + p.name + "=" + num(v) + ": parameter '" + p.name + "' of cell '" +
                      cell.name() + "' (" + cell.At(p.line) + ") accepts [" + num(p.min) + ", " +
                      num(p.max) + "]");
    }
    out.push_back(v);
  }
  for (const auto& [name, v] : config.cell_parameters) {
    const bool known = std::any_of(cell.parameters().begin(), cell.parameters().end(),
                                   [&](const ParameterDef& p) { return p.name == name; });
    if (!known) {
      std::string names;
      for (const ParameterDef& p : cell.parameters()) {
        if (p.key.empty()) names += (names.empty() ? "" : ", ") + p.name;
      }
      throw CellError("cell." + name + ": cell '" + cell.name() + "' (" + cell.source() +
                      ") has no parameter '" + name +
                      "' (its own parameters: " + (names.empty() ? "none" : names) + ")");
    }
  }
  return out;
}

Process::Process(const ProcessConfig& config) : Process(DefaultCell(), config) {}

Process::Process(std::shared_ptr<const Cell> cell, const ProcessConfig& config,
                 const HumanConfig& human)
    : cell_(std::move(cell)), config_(config) {
  const Cell& c = *cell_;
  parameters_ = BindParameters(c, config, human);
  // the variables' bounds and initial values
  const int zeros[kMaxFluents] = {};
  for (const FluentDef& f : c.fluents()) {
    const double lo = Bind(f.lo).Eval(zeros), hi = Bind(f.hi).Eval(zeros);
    const double init = Bind(f.initial).Eval(zeros);
    for (double v : {lo, hi, init}) {
      if (v != std::floor(v) || std::abs(v) > 1e9) {
        throw CellError(c.At(f.line) + ": state variable '" + f.name +
                        "': its bounds and initial value must be whole numbers, got " +
                        std::to_string(v));
      }
    }
    if (!(lo <= init && init <= hi)) {
      throw CellError(c.At(f.line) + ": state variable '" + f.name + "' starts at " +
                      std::to_string(int(init)) + ", outside its bounds [" +
                      std::to_string(int(lo)) + ", " + std::to_string(int(hi)) + "]");
    }
    lo_.push_back(int(lo));
    hi_.push_back(int(hi));
    initial_.push_back(int(init));
  }
  for (const ActionDef& a : c.actions()) {
    std::vector<BoundVariant> variants;
    for (const VariantDef& v : a.variants) {
      BoundVariant b;
      for (const Expr& e : v.when) b.when.push_back(Bind(e));
      for (const VisitDef& vis : v.visits) b.effects.push_back(Bind(vis.effects));
      variants.push_back(std::move(b));
    }
    actions_.push_back(std::move(variants));
  }
  for (const Expr& e : c.complete()) complete_.push_back(Bind(e));
  counts_.resize(kRewardKeys.size());
  totals_.resize(kRewardKeys.size());
  for (const RewardDef& r : c.rewards()) {
    counts_[r.key] = Bind(r.count);
    totals_[r.key] = Bind(r.total);
    total_[r.key] = static_cast<int>(totals_[r.key].Eval(zeros));
    progress_[r.key] = r.progress;
  }
  for (const ObsRowDef& row : c.observation()) {
    std::vector<Expr> values;
    for (const Expr& e : row.values) values.push_back(Bind(e));
    observation_.push_back(std::move(values));
  }
  for (const DisplayDef& d : c.display()) {
    display_.push_back({Bind(d.value), Bind(d.shown), Bind(d.colour)});
  }
}

std::vector<EffectGroup> Process::Bind(const std::vector<EffectGroup>& effects) const {
  std::vector<EffectGroup> out = effects;
  for (EffectGroup& g : out) {
    for (Expr& e : g.when) e = Bind(e);
    for (Assignment& a : g.assign) a.value = Bind(a.value);
  }
  return out;
}

ProcessState Process::Initial() const {
  ProcessState s;
  std::copy(initial_.begin(), initial_.end(), s.v.begin());
  return s;
}

bool Process::Holds(const std::vector<Expr>& when, const ProcessState& s) {
  for (const Expr& e : when) {
    if (e.Eval(s.v.data()) == 0) return false;
  }
  return true;
}

bool Process::Valid(const ProcessState& s, int action, int tool) const {
  if (action < 0 || action >= num_actions()) return false;
  const ActionDef& def = cell_->action(action);
  if (def.tool >= 0 && tool != def.tool) return false;
  if (def.role == ActionRole::kWait) return true;
  const ProcessState* state = &s;
  ProcessState with;
  if (tool != s.tool()) {
    with = s;
    with.v[0] = tool;
    state = &with;
  }
  for (const BoundVariant& v : actions_[action]) {
    if (Holds(v.when, *state)) return true;
  }
  return false;
}

int Process::Variant(const ProcessState& s, int action) const {
  const std::vector<BoundVariant>& variants = actions_[action];
  for (size_t i = 0; i < variants.size(); ++i) {
    if (Holds(variants[i].when, s)) return static_cast<int>(i);
  }
  return 0;
}

ActionMask Process::Mask(const ProcessState& s) const {
  ActionMask m{};
  for (int a = 0; a < num_actions(); ++a) m[a] = Valid(s, a, s.tool());
  return m;
}

bool Process::AnyProductive(const ProcessState& s, int tool) const {
  for (int a = 0; a < num_actions(); ++a) {
    if (cell_->action(a).productive && Valid(s, a, tool)) return true;
  }
  return false;
}

bool Process::AnyProductiveWithOtherTool(const ProcessState& s) const {
  for (int t = 0; t < cell_->num_tools(); ++t) {
    if (t != s.tool() && AnyProductive(s, t)) return true;
  }
  return false;
}

std::array<int, kRewardKeys.size()> Process::Counts(const ProcessState& s) const {
  std::array<int, kRewardKeys.size()> out{};
  for (size_t k = 0; k < kRewardKeys.size(); ++k) {
    if (!counts_[k].empty()) out[k] = static_cast<int>(counts_[k].Eval(s.v.data()));
  }
  return out;
}

WorkLeft Process::Remaining(const ProcessState& s) const {
  WorkLeft w;
  const auto counts = Counts(s);
  for (size_t k = 0; k < kRewardKeys.size(); ++k) w.left[k] = std::max(0, total_[k] - counts[k]);
  return w;
}

bool Process::OrderComplete(const ProcessState& s) const { return Holds(complete_, s); }

double Process::Progress(const ProcessState& s) const {
  const auto counts = Counts(s);
  int done = 0, total = 0;
  for (size_t k = 0; k < kRewardKeys.size(); ++k) {
    if (!progress_[k]) continue;
    done += counts[k];
    total += total_[k];
  }
  if (total <= 0) return OrderComplete(s) ? 1.0 : 0.0;
  return std::min(1.0, done / static_cast<double>(total));
}

void Process::Apply(const std::vector<EffectGroup>& effects, ProcessState* s) const {
  for (const EffectGroup& g : effects) {
    if (!Holds(g.when, *s)) continue;
    for (const Assignment& a : g.assign) {
      const double v = a.value.Eval(s->v.data());
      const long next = std::lround(a.add ? s->v[a.fluent] + v : v);
      if (next < lo_[a.fluent] || next > hi_[a.fluent]) {
        throw std::logic_error(cell_->At(g.line) + ": an effect takes '" +
                               cell_->fluents()[a.fluent].name + "' to " + std::to_string(next) +
                               ", outside its bounds [" + std::to_string(lo_[a.fluent]) + ", " +
                               std::to_string(hi_[a.fluent]) + "]");
      }
      s->v[a.fluent] = static_cast<int>(next);
    }
  }
}

void Process::ApplyVisit(ProcessState* s, int action, int variant, int visit) const {
  Apply(actions_[action][variant].effects[visit], s);
}

}  // namespace hrc
