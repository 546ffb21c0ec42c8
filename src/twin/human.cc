#include "hrc/twin/human.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace hrc {

int HumanState::RemainingRoute(int zones[kMaxLegs]) const {
  int n = 0;
  for (int i = leg; i < num_legs; ++i) zones[n++] = legs[i].zone;
  return n;
}

namespace {

// a range of the description under `config`: its key's, else its own
Range RangeOf(const RangeRef& r, const HumanConfig& human) {
  if (r.key.empty()) return r.value;
  Config c;
  c.human = human;
  Range out;
  ConfigNumber(c, r.key + ".min", &out.min);
  ConfigNumber(c, r.key + ".max", &out.max);
  return out;
}

}  // namespace

Human::Human(const HumanConfig& config, const Process& process, const CellLayout& layout,
             std::shared_ptr<const HumanTrace> trace)
    : config_(config), process_(&process), layout_(layout), trace_(std::move(trace)) {
  const Cell& cell = process.cell();
  const std::vector<double> parameters = BindParameters(cell, process.config(), config);
  for (const WeightDef& w : cell.weights()) weight_ranges_.push_back(RangeOf(w.range, config));
  for (const TaskDef& t : cell.tasks()) {
    BoundTask b;
    for (const Expr& e : t.when) b.when.push_back(e.Bind(parameters));
    b.deficit = !t.level.empty();
    if (b.deficit) {
      b.level = t.level.Bind(parameters);
      b.capacity = t.capacity.Bind(parameters);
      b.boost = t.boost.Bind(parameters);
      b.below = t.below.Bind(parameters);
    }
    for (const LegDef& l : t.legs) {
      b.zones.push_back(l.zone);
      b.work.push_back(RangeOf(l.work, config));
    }
    b.effects = t.effects;
    b.effects_at = t.effects_at;
    for (EffectGroup& g : b.effects) {
      for (Expr& e : g.when) e = e.Bind(parameters);
      for (Assignment& a : g.assign) a.value = a.value.Bind(parameters);
    }
    tasks_.push_back(std::move(b));
    weight_group_.push_back(t.weight);
  }
  start_zone_ = cell.start_zone();
  idle_task_ = cell.idle_task();
}

int Human::LastZone(int task) const { return tasks_[task].zones.back(); }

void Human::DrawWeights(HumanState* h) const {
  // one draw per weight group, in group order; tasks of a group share it
  for (size_t g = 0; g < weight_ranges_.size(); ++g) {
    const double w = h->rng.Uniform(weight_ranges_[g]);
    for (int t = 0; t < num_tasks(); ++t) {
      if (weight_group_[t] == static_cast<int>(g)) h->weight[t] = w;
    }
  }
}

void Human::Reset(const ProcessState& state, uint64_t seed, HumanState* h) const {
  *h = HumanState();
  h->rng.Seed(seed);
  DrawWeights(h);
  h->position = ZonePoint(start_zone_);
  h->velocity = {0, 0};
  if (trace_) {
    ProcessState unchanged = state;
    h->task = trace_->At(0, &h->trace_point).task;
    FollowTrace(&unchanged, h);
    return;
  }
  StartTask(state, h);
}

bool Human::FollowTrace(ProcessState* state, HumanState* h) const {
  const TraceSample s = trace_->At(h->trace_t, &h->trace_point);
  bool changed = false;
  if (s.task != h->task) {
    // the labelled task ended: its effect, if the human is at the task's last zone
    const Point2& zone = ZonePoint(LastZone(h->task));
    if (std::hypot(zone[0] - h->position[0], zone[1] - h->position[1]) <= HumanTrace::kZoneRadius) {
      changed = ApplyEffects(state, h->task);  // a recorded task's effects: at its end
    }
    h->task = s.task;
    ++h->tasks_started;
  }
  h->position = s.position;
  h->velocity = s.velocity;
  h->walking = s.walking;
  h->num_legs = 1;
  h->leg = 0;
  h->legs[0] = {s.next_zone, s.task_left_s};
  h->work_left = s.task_left_s;
  h->speed = std::max(0.1, std::hypot(s.velocity[0], s.velocity[1]));
  return changed;
}

void Human::KeyTaskStreams(uint64_t key, HumanState* h) const {
  h->task_key = key | 1;  // never 0 (0: one sequential stream)
  h->tasks_started = 0;
}

void Human::StartTask(const ProcessState& s, HumanState* h) const {
  if (h->task_key != 0) {
    h->rng.Seed(h->task_key ^ (static_cast<uint64_t>(h->tasks_started) * 0x9e3779b97f4a7c15ULL));
  }
  ++h->tasks_started;
  double w[kMaxTasks];
  TaskWeights(s, h->weight, w);
  h->task = h->rng.Categorical(w, num_tasks());
  const BoundTask& def = tasks_[h->task];
  const int legs = static_cast<int>(def.zones.size());
  for (int i = 0; i < legs; ++i) h->legs[i] = {def.zones[i], h->rng.Uniform(def.work[i])};
  h->num_legs = legs;
  h->speed = h->rng.Uniform(config_.walk_speed);
  h->leg = 0;
  h->walking = true;
  h->work_left = h->legs[0].work_s;
}

void Human::TaskWeights(const ProcessState& s, const std::array<double, kMaxTasks>& weight,
                        double w[kMaxTasks]) const {
  // a task's weight: 0 unless the line calls for it; a deficit scales it (a low feeder)
  for (int t = 0; t < num_tasks(); ++t) {
    const BoundTask& def = tasks_[t];
    w[t] = 0;
    if (!Process::Holds(def.when, s)) continue;
    if (!def.deficit) {
      w[t] = weight[t];
      continue;
    }
    const double level = def.level.Eval(s.v.data()), cap = def.capacity.Eval(s.v.data());
    const double low = level <= def.below.Eval(s.v.data()) ? def.boost.Eval(s.v.data()) : 1.0;
    w[t] = weight[t] * low * (cap - level) / cap;
  }
}

void Human::Hold(int zone, double seconds, HumanState* h) const {
  h->position = ZonePoint(zone);
  h->velocity = {0, 0};
  h->task = idle_task_;
  h->num_during = 0;
  h->legs[0] = {zone, seconds};
  h->num_legs = 1;
  h->leg = 0;
  h->walking = false;
  h->work_left = seconds;
}

bool Human::ApplyEffects(ProcessState* s, int task) const {
  const ProcessState before = *s;
  process_->Apply(tasks_[task].effects, s);
  return !(before == *s);
}

bool Human::Finish(ProcessState* s, HumanState* h) const {
  const BoundTask& def = tasks_[h->task];
  if (def.effects_at == EffectTiming::kDuring) {
    h->work_left = 0;
    return TakeDuringSteps(s, h);
  }
  return def.effects_at == EffectTiming::kEnd && ApplyEffects(s, h->task);
}

bool Human::BeginLastWork(ProcessState* s, HumanState* h) const {
  const BoundTask& def = tasks_[h->task];
  h->num_during = 0;
  if (def.effects_at == EffectTiming::kStart) return ApplyEffects(s, h->task);
  if (def.effects_at != EffectTiming::kDuring) return false;
  // the steps are fixed now, from the line as the work starts
  for (const EffectGroup& g : def.effects) {
    if (!Process::Holds(g.when, *s)) continue;
    for (const Assignment& a : g.assign) {
      const double v = a.value.Eval(s->v.data());
      const long delta = a.add ? std::lround(v) : std::lround(v) - s->v[a.fluent];
      if (delta == 0) continue;
      h->during[h->num_during++] = {a.fluent, delta > 0 ? 1 : -1,
                                    static_cast<int>(std::labs(delta)), 0};
    }
  }
  return TakeDuringSteps(s, h);
}

bool Human::TakeDuringSteps(ProcessState* s, HumanState* h) const {
  const double work = h->legs[h->leg].work_s;
  const double done = work > 0 ? std::clamp(1 - h->work_left / work, 0.0, 1.0) : 1.0;
  bool changed = false;
  for (int i = 0; i < h->num_during; ++i) {
    DuringStep& d = h->during[i];
    // the k-th of n steps once k/n of the work is done (the last exactly at its end)
    const int due =
        h->work_left <= 0 ? d.total : static_cast<int>(std::floor(done * d.total + 1e-9));
    for (; d.done < std::min(due, d.total); ++d.done) {
      const int next = s->v[d.fluent] + d.sign;
      // a step that would leave the variable's bounds is not taken (the robot took from the
      // line meanwhile, or put into it)
      if (next < process_->lo(d.fluent) || next > process_->hi(d.fluent)) continue;
      s->v[d.fluent] = next;
      changed = true;
    }
  }
  return changed;
}

bool Human::Step(double dt, ProcessState* state, HumanState* h) const {
  if (trace_) {
    h->trace_t += dt;
    return FollowTrace(state, h);
  }
  bool changed = false;
  for (int guard = 0; dt > 0 && guard < 64; ++guard) {
    if (h->walking) {
      const Point2& goal = ZonePoint(h->legs[h->leg].zone);
      double dx = goal[0] - h->position[0], dy = goal[1] - h->position[1];
      double dist = std::sqrt(dx * dx + dy * dy);
      double reach = h->speed * dt;
      if (dist <= reach) {
        h->position = goal;
        h->velocity = {0, 0};
        h->walking = false;
        dt -= dist / h->speed;
        if (h->leg + 1 == h->num_legs) changed |= BeginLastWork(state, h);
      } else {
        h->velocity = {h->speed * dx / dist, h->speed * dy / dist};
        h->position[0] += h->velocity[0] * dt;
        h->position[1] += h->velocity[1] * dt;
        dt = 0;
      }
      continue;
    }
    if (h->work_left > dt) {
      h->work_left -= dt;
      if (h->num_during > 0 && h->leg + 1 == h->num_legs) changed |= TakeDuringSteps(state, h);
      break;
    }
    dt -= h->work_left;
    if (h->leg + 1 < h->num_legs) {
      ++h->leg;
      h->work_left = h->legs[h->leg].work_s;
      h->walking = true;
    } else {
      changed |= Finish(state, h);
      h->num_during = 0;
      StartTask(*state, h);
    }
  }
  return changed;
}

double Human::TaskTimeLeft(const HumanState& h) const {
  if (trace_) return h.work_left;  // until the trace's label changes
  double t = 0;
  Point2 p = h.position;
  for (int i = h.leg; i < h.num_legs; ++i) {
    if (i > h.leg || h.walking) {
      const Point2& g = ZonePoint(h.legs[i].zone);
      t += std::hypot(g[0] - p[0], g[1] - p[1]) / h.speed;
      p = g;
    }
    t += (i == h.leg && !h.walking) ? h.work_left : h.legs[i].work_s;
  }
  return t;
}

}  // namespace hrc
