#include "hrc/twin/cell_check.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>
#include <vector>

namespace hrc {
namespace {

// a closed range of values a variable or an expression may take
struct Interval {
  double lo = 0, hi = 0;
  bool MayBeNonzero() const { return !(lo == 0 && hi == 0); }
};

// the interval of a bound expression over the variables' intervals `x`
Interval Eval(const Expr& e, const std::vector<Interval>& x) {
  using Op = Expr::Op;
  std::vector<Interval> st;
  for (const Expr::Step& s : e.steps()) {
    switch (s.op) {
      case Op::kConst:
        st.push_back({s.value, s.value});
        continue;
      case Op::kFluent:
        st.push_back(x[s.index]);
        continue;
      case Op::kParameter:
        st.push_back({-1e18, 1e18});
        continue;
      case Op::kNeg:
        st.back() = {-st.back().hi, -st.back().lo};
        continue;
      default:
        break;
    }
    const Interval b = st.back();
    st.pop_back();
    Interval& a = st.back();
    auto bool_of = [](bool may_true, bool may_false) {
      return Interval{may_false ? 0.0 : 1.0, may_true ? 1.0 : 0.0};
    };
    switch (s.op) {
      case Op::kAdd:
        a = {a.lo + b.lo, a.hi + b.hi};
        break;
      case Op::kSub:
        a = {a.lo - b.hi, a.hi - b.lo};
        break;
      case Op::kMul: {
        const double p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
        a = {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
        break;
      }
      case Op::kDiv:
        // a ratio's bounds matter little to reachability: keep them wide but finite
        if (b.lo > 0 || b.hi < 0) {
          const double p[4] = {a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi};
          a = {std::min(0.0, *std::min_element(p, p + 4)),
               std::max(0.0, *std::max_element(p, p + 4))};
        } else {
          a = {std::min({0.0, a.lo, -a.hi}), std::max({0.0, a.hi, -a.lo})};
        }
        break;
      case Op::kMax:
        a = {std::max(a.lo, b.lo), std::max(a.hi, b.hi)};
        break;
      case Op::kMin:
        a = {std::min(a.lo, b.lo), std::min(a.hi, b.hi)};
        break;
      case Op::kLt:
        a = bool_of(a.lo < b.hi, a.hi >= b.lo);
        break;
      case Op::kLe:
        a = bool_of(a.lo <= b.hi, a.hi > b.lo);
        break;
      case Op::kGt:
        a = bool_of(a.hi > b.lo, a.lo <= b.hi);
        break;
      case Op::kGe:
        a = bool_of(a.hi >= b.lo, a.lo < b.hi);
        break;
      case Op::kEq:
        a = bool_of(a.lo <= b.hi && b.lo <= a.hi, !(a.lo == a.hi && b.lo == b.hi && a.lo == b.lo));
        break;
      case Op::kNe:
        a = bool_of(!(a.lo == a.hi && b.lo == b.hi && a.lo == b.lo), a.lo <= b.hi && b.lo <= a.hi);
        break;
      default:
        break;
    }
  }
  return st.empty() ? Interval{} : st.back();
}

// the first condition of `when` that cannot hold (-1: all may)
int Blocker(const std::vector<Expr>& when, const std::vector<Interval>& x) {
  for (size_t i = 0; i < when.size(); ++i) {
    if (!Eval(when[i], x).MayBeNonzero()) return static_cast<int>(i);
  }
  return -1;
}

bool MayHold(const std::vector<Expr>& when, const std::vector<Interval>& x) {
  return Blocker(when, x) < 0;
}

std::string Num(double v) {
  return std::abs(v) >= 1e17 ? (v < 0 ? "-inf" : "inf") : std::to_string(static_cast<long>(v));
}

// the rows of the description, bound to the process's numbers
struct Bound {
  struct Variant {
    int action, tool;
    std::vector<Expr> when;
    std::vector<std::vector<EffectGroup>> effects;  // per visit
    std::vector<int> attach;                        // per visit: the tool attached (-1: none)
  };
  struct Task {
    std::vector<Expr> when;
    std::vector<EffectGroup> effects;
  };
  std::vector<Variant> variants;
  std::vector<Task> tasks;
  std::vector<Expr> complete;
};

Bound BindAll(const Process& p) {
  const Cell& cell = p.cell();
  Bound b;
  for (int a = 0; a < cell.num_actions(); ++a) {
    const ActionDef& def = cell.action(a);
    for (const VariantDef& v : def.variants) {
      Bound::Variant bv{a, def.tool, {}, {}, {}};
      for (const Expr& e : v.when) bv.when.push_back(p.Bind(e));
      for (const VisitDef& visit : v.visits) {
        bv.effects.push_back(p.Bind(visit.effects));
        bv.attach.push_back(visit.tool_op == ToolOp::kAttach ? visit.tool : -1);
      }
      b.variants.push_back(std::move(bv));
    }
  }
  for (const TaskDef& t : cell.tasks()) {
    Bound::Task bt;
    for (const Expr& e : t.when) bt.when.push_back(p.Bind(e));
    bt.effects = p.Bind(t.effects);
    b.tasks.push_back(std::move(bt));
  }
  for (const Expr& e : cell.complete()) b.complete.push_back(p.Bind(e));
  return b;
}

// widens `x[f]` to hold `v`, within the variable's bounds; returns whether it grew
bool Widen(const Process& p, int f, Interval v, std::vector<Interval>* x) {
  v.lo = std::max(v.lo, double(p.lo(f)));
  v.hi = std::min(v.hi, double(p.hi(f)));
  Interval& cur = (*x)[f];
  bool grew = false;
  if (v.lo < cur.lo) cur.lo = v.lo, grew = true;
  if (v.hi > cur.hi) cur.hi = v.hi, grew = true;
  return grew;
}

bool ApplyRelaxed(const Process& p, const std::vector<EffectGroup>& effects,
                  std::vector<Interval>* x) {
  bool grew = false;
  for (const EffectGroup& g : effects) {
    if (!MayHold(g.when, *x)) continue;
    for (const Assignment& a : g.assign) {
      const Interval v = Eval(a.value, *x);
      const Interval& cur = (*x)[a.fluent];
      grew |= Widen(p, a.fluent, a.add ? Interval{cur.lo + v.lo, cur.hi + v.hi} : v, x);
    }
  }
  return grew;
}

// the interval relaxation's fixpoint from the initial state
std::vector<Interval> Reachable(const Process& p, const Bound& b) {
  const ProcessState s0 = p.Initial();
  std::vector<Interval> x;
  for (int f = 0; f < p.cell().num_fluents(); ++f) x.push_back({double(s0.v[f]), double(s0.v[f])});
  for (int round = 0; round < 100000; ++round) {
    bool grew = false;
    for (const Bound::Variant& v : b.variants) {
      if (v.tool >= 0 && !(x[0].lo <= v.tool && v.tool <= x[0].hi)) continue;
      if (!MayHold(v.when, x)) continue;
      for (size_t i = 0; i < v.effects.size(); ++i) {
        grew |= ApplyRelaxed(p, v.effects[i], &x);
        if (v.attach[i] >= 0) grew |= Widen(p, 0, {double(v.attach[i]), double(v.attach[i])}, &x);
      }
    }
    for (const Bound::Task& t : b.tasks) {
      if (MayHold(t.when, x)) grew |= ApplyRelaxed(p, t.effects, &x);
    }
    if (!grew) break;
  }
  return x;
}

// the variables a condition reads, with their reachable ranges ("shipped_A in [0, 0]")
std::string Ranges(const Cell& cell, const Expr& e, const std::vector<Interval>& x) {
  std::vector<int> fs;
  e.Fluents(&fs);
  std::sort(fs.begin(), fs.end());
  fs.erase(std::unique(fs.begin(), fs.end()), fs.end());
  std::string out;
  for (int f : fs) {
    out += (out.empty() ? "" : ", ") + cell.fluents()[f].name + " reaches only [" + Num(x[f].lo) +
           ", " + Num(x[f].hi) + "]";
  }
  return out.empty() ? "it reads no state" : out;
}

// the rows whose effects change variable `f`
std::string Writers(const Cell& cell, int f) {
  std::string out;
  auto writes = [&](const std::vector<EffectGroup>& effects) {
    for (const EffectGroup& g : effects) {
      for (const Assignment& a : g.assign) {
        if (a.fluent == f) return true;
      }
    }
    return false;
  };
  for (const ActionDef& a : cell.actions()) {
    bool w = false;
    for (const VariantDef& v : a.variants) {
      for (const VisitDef& visit : v.visits) w = w || writes(visit.effects);
    }
    if (w) out += (out.empty() ? "" : ", ") + ("action '" + a.name + "'");
  }
  for (const TaskDef& t : cell.tasks()) {
    if (writes(t.effects)) out += (out.empty() ? "" : ", ") + ("task '" + t.name + "'");
  }
  return out.empty() ? "no action or task changes it" : "changed by " + out;
}

// a concrete line state, hashed by its variables
struct StateHash {
  size_t operator()(const std::vector<int>& v) const {
    uint64_t h = 1469598103934665603ULL;
    for (int x : v) h = (h ^ static_cast<uint32_t>(x)) * 1099511628211ULL;
    return static_cast<size_t>(h);
  }
};

// applies every visit of a variant, as the twin does one after another
void ApplyVariant(const Process& p, const Bound::Variant& v, ProcessState* s) {
  for (size_t i = 0; i < v.effects.size(); ++i) {
    p.Apply(v.effects[i], s);
    if (v.attach[i] >= 0) s->v[0] = v.attach[i];
  }
}

// depth first over the reachable line states (the robot's actions before the human's tasks, so
// that a completable order is found after about as many states as it has steps): complete when
// one completes the order, never when every reachable one has been seen without, undecided when
// the budget ran out first
enum class Search { kComplete, kNever, kUndecided };
Search Complete(const Process& p, const Bound& b, long* seen_states, ProcessState* furthest) {
  const int n = p.cell().num_fluents();
  auto key = [n](const ProcessState& s) { return std::vector<int>(s.v.begin(), s.v.begin() + n); };
  std::unordered_set<std::vector<int>, StateHash> seen;
  std::vector<ProcessState> open;
  const ProcessState s0 = p.Initial();
  open.push_back(s0);
  seen.insert(key(s0));
  double best = -1;
  while (!open.empty()) {
    const ProcessState s = open.back();
    open.pop_back();
    if (p.OrderComplete(s)) return Search::kComplete;
    const double progress = p.Progress(s);
    if (progress > best) best = progress, *furthest = s;
    auto push = [&](const ProcessState& next) {
      if (seen.size() >= static_cast<size_t>(kMaxCheckStates)) return;
      if (seen.insert(key(next)).second) open.push_back(next);
    };
    // pushed in reverse: the last pushed is explored first
    for (auto t = b.tasks.rbegin(); t != b.tasks.rend(); ++t) {
      if (!Process::Holds(t->when, s)) continue;
      ProcessState next = s;
      try {
        p.Apply(t->effects, &next);
      } catch (const std::logic_error&) {
        continue;  // an effect past a variable's bounds: the twin would refuse it too
      }
      push(next);
    }
    for (auto v = b.variants.rbegin(); v != b.variants.rend(); ++v) {
      if (v->tool >= 0 && s.tool() != v->tool) continue;
      if (!Process::Holds(v->when, s)) continue;
      ProcessState next = s;
      try {
        ApplyVariant(p, *v, &next);
      } catch (const std::logic_error&) {
        continue;
      }
      push(next);
    }
    *seen_states = static_cast<long>(seen.size());
    if (seen.size() >= static_cast<size_t>(kMaxCheckStates)) return Search::kUndecided;
  }
  return Search::kNever;
}

}  // namespace

void CheckActions(const Process& process) {
  const Cell& cell = process.cell();
  const Bound b = BindAll(process);
  const std::vector<Interval> x = Reachable(process, b);
  for (int a = 0; a < cell.num_actions(); ++a) {
    const ActionDef& def = cell.action(a);
    if (def.variants.empty()) continue;  // wait
    bool any = false;
    std::string why;
    int vi = 0;
    for (const Bound::Variant& v : b.variants) {
      if (v.action != a) continue;
      const VariantDef& d = def.variants[vi++];
      const bool tool_ok = v.tool < 0 || (x[0].lo <= v.tool && v.tool <= x[0].hi);
      const int blocked = Blocker(v.when, x);
      if (tool_ok && blocked < 0) {
        any = true;
        break;
      }
      if (why.empty()) {
        why = !tool_ok ? "its tool is never mounted"
                       : cell.At(d.line) + ": condition '" + d.when[blocked].text() +
                             "' never holds (" + Ranges(cell, v.when[blocked], x) + ")";
      }
    }
    if (!any) {
      throw CellError(cell.At(def.line) + ": action '" + def.name + "' can never be valid: " + why);
    }
  }
}

void CheckOrder(const Process& process) {
  const Cell& cell = process.cell();
  const Bound b = BindAll(process);
  const std::vector<Interval> x = Reachable(process, b);
  // every condition of the order may hold
  const int blocked = Blocker(b.complete, x);
  if (blocked >= 0) {
    std::vector<int> fs;
    b.complete[blocked].Fluents(&fs);
    std::string writers;
    for (int f : fs) writers += "; " + cell.fluents()[f].name + ": " + Writers(cell, f);
    throw CellError(cell.At(cell.complete_line()) + ": the order can never complete: '" +
                    cell.complete()[blocked].text() + "' never holds (" +
                    Ranges(cell, b.complete[blocked], x) + writers + ")");
  }
  // and together, from the initial state
  long states = 0;
  ProcessState furthest = process.Initial();
  if (Complete(process, b, &states, &furthest) == Search::kNever) {
    std::string unmet;
    for (size_t i = 0; i < b.complete.size(); ++i) {
      if (b.complete[i].Eval(furthest.v.data()) == 0) {
        unmet += (unmet.empty() ? "'" : ", '") + cell.complete()[i].text() + "'";
      }
    }
    std::string state;
    for (int f = 0; f < cell.num_fluents(); ++f) {
      state += (f ? ", " : "") + cell.fluents()[f].name + "=" + std::to_string(furthest.v[f]);
    }
    throw CellError(cell.At(cell.complete_line()) +
                    ": the order can never complete from the initial state: " + "none of the " +
                    std::to_string(states) + " line states the actions and tasks reach meets " +
                    unmet + " (the furthest: " + state + ")");
  }
}

void CheckCell(const Process& process) {
  CheckActions(process);
  CheckOrder(process);
}

}  // namespace hrc
