#include "hrc/twin/human.h"

#include <cmath>

namespace hrc {

int HumanState::RemainingRoute(int zones[2]) const {
  int n = 0;
  for (int i = leg; i < num_legs; ++i) zones[n++] = legs[i].zone;
  return n;
}

Human::Human(const HumanConfig& config, const Process& process, const CellLayout& layout,
             std::shared_ptr<const HumanTrace> trace)
    : config_(config), process_(&process), layout_(layout), trace_(std::move(trace)) {}

void Human::DrawWeights(HumanState* h) const {
  // one draw per weight group, in group order; tasks of a group share it
  const Range* ranges[] = {&config_.weight_restock, &config_.weight_close_lid,
                           &config_.weight_bring_box, &config_.weight_desk};
  for (int g = 0; g < static_cast<int>(TaskWeight::kNumWeights); ++g) {
    const double w = h->rng.Uniform(*ranges[g]);
    for (int t = 0; t < kNumHumanTasks; ++t) {
      if (static_cast<int>(HumanTaskTable()[t].weight) == g) h->weight[t] = w;
    }
  }
}

void Human::Reset(const ProcessState& state, uint64_t seed, HumanState* h) const {
  *h = HumanState();
  h->rng.Seed(seed);
  DrawWeights(h);
  h->position = ZonePoint(kZoneDesk);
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
    const HumanTaskDef& def = HumanTaskTable()[h->task];
    const Point2& zone = ZonePoint(def.legs[def.num_legs - 1].zone);
    if (std::hypot(zone[0] - h->position[0], zone[1] - h->position[1]) <= HumanTrace::kZoneRadius) {
      changed = Finish(state, *h);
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
  double w[kNumHumanTasks];
  TaskWeights(s, h->weight, w);
  h->task = h->rng.Categorical(w, kNumHumanTasks);
  const HumanTaskDef& def = HumanTaskTable()[h->task];
  for (int i = 0; i < def.num_legs; ++i) {
    h->legs[i] = {def.legs[i].zone, h->rng.Uniform(config_.*def.legs[i].work)};
  }
  h->num_legs = def.num_legs;
  h->speed = h->rng.Uniform(config_.walk_speed);
  h->leg = 0;
  h->walking = true;
  h->work_left = h->legs[0].work_s;
}

void Human::TaskWeights(const ProcessState& s, const std::array<double, kNumHumanTasks>& weight,
                        double w[kNumHumanTasks]) const {
  // weights depend on the line state: a full open box, a low feeder, an empty slot
  const int cap = process_->config().feeder_capacity;
  const int box_cap = process_->config().box_capacity;
  for (int t = 0; t < kNumHumanTasks; ++t) {
    w[t] = 0;
    const HumanTaskDef& def = HumanTaskTable()[t];
    switch (def.effect) {
      case HumanEffect::kRestock: {
        const int level = s.feeder[def.arg];
        if (level < cap) {
          double low = level <= config_.low_feeder_level ? config_.low_feeder_boost : 1.0;
          w[t] = weight[t] * low * (cap - level) / cap;
        }
        break;
      }
      case HumanEffect::kCloseLid: {
        const BoxSlot& b = s.slot[def.arg];
        if (b.present && !b.closed && b.fill >= box_cap) w[t] = weight[t];
        break;
      }
      case HumanEffect::kBringBox:
        if (!s.slot[def.arg].present) w[t] = weight[t];
        break;
      case HumanEffect::kNone:
        w[t] = weight[t];
        break;
    }
  }
}

void Human::Hold(int zone, double seconds, HumanState* h) const {
  h->position = ZonePoint(zone);
  h->velocity = {0, 0};
  h->task = kDeskWork;
  h->legs[0] = {zone, seconds};
  h->num_legs = 1;
  h->leg = 0;
  h->walking = false;
  h->work_left = seconds;
}

bool Human::Finish(ProcessState* s, const HumanState& h) const {
  ProcessState before = *s;
  const HumanTaskDef& def = HumanTaskTable()[h.task];
  switch (def.effect) {
    case HumanEffect::kRestock:
      process_->Restock(s, def.arg);
      break;
    case HumanEffect::kCloseLid:
      process_->CloseLid(s, def.arg);
      break;
    case HumanEffect::kBringBox:
      process_->BringEmptyBox(s, def.arg);
      break;
    case HumanEffect::kNone:
      break;
  }
  return before.feeder != s->feeder || before.slot[0].closed != s->slot[0].closed ||
         before.slot[1].closed != s->slot[1].closed ||
         before.slot[0].present != s->slot[0].present ||
         before.slot[1].present != s->slot[1].present;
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
      break;
    }
    dt -= h->work_left;
    if (h->leg + 1 < h->num_legs) {
      ++h->leg;
      h->work_left = h->legs[h->leg].work_s;
      h->walking = true;
    } else {
      changed |= Finish(state, *h);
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
