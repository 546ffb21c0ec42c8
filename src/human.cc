#include "hrc/human.h"

#include <cmath>

namespace hrc {

const char* HumanTaskName(int task) {
  static const char* names[kNumHumanTasks] = {"restock A",   "restock B",   "close lid L",
                                              "close lid R", "bring box L", "bring box R",
                                              "desk work"};
  return (task >= 0 && task < kNumHumanTasks) ? names[task] : "?";
}

std::array<double, 2> HumanZonePoint(int zone) {
  static const std::array<double, 2> points[kNumHumanZones] = {
      {-1.0, -0.75}, {-0.35, -0.75}, {0.35, -0.75}, {1.0, -0.75},
      {0.0, -2.85},  {-2.6, -1.25},  {2.6, -1.65}};
  return points[zone];
}

Human::Human(const HumanConfig& config, const Process& process)
    : config_(config), process_(&process) {}

void Human::Reset(const ProcessState& state, Rng* rng) {
  weight_[kRestockA] = weight_[kRestockB] = rng->Uniform(config_.weight_restock);
  weight_[kCloseLidL] = weight_[kCloseLidR] = rng->Uniform(config_.weight_close_lid);
  weight_[kBringBoxL] = weight_[kBringBoxR] = rng->Uniform(config_.weight_bring_box);
  weight_[kDeskWork] = rng->Uniform(config_.weight_desk);
  pos_ = HumanZonePoint(kZoneDesk);
  vel_ = {0, 0};
  StartTask(state, rng);
}

void Human::StartTask(const ProcessState& s, Rng* rng) {
  // weights depend on the line state: a full open box, a low feeder, an empty slot
  const int cap = process_->config().feeder_capacity;
  const int box_cap = process_->config().box_capacity;
  double w[kNumHumanTasks] = {};
  for (int t = 0; t < 2; ++t) {
    int level = s.feeder[t];
    if (level < cap) {
      double low = level <= config_.low_feeder_level ? config_.low_feeder_boost : 1.0;
      w[kRestockA + t] = weight_[kRestockA + t] * low * (cap - level) / cap;
    }
    const BoxSlot& b = s.slot[t];
    if (b.present && !b.closed && b.fill >= box_cap) w[kCloseLidL + t] = weight_[kCloseLidL + t];
    if (!b.present) w[kBringBoxL + t] = weight_[kBringBoxL + t];
  }
  w[kDeskWork] = weight_[kDeskWork];
  task_ = rng->Categorical(w, kNumHumanTasks);

  switch (task_) {
    case kRestockA:
    case kRestockB:
      legs_[0] = {kZoneShelf, rng->Uniform(config_.pick_s)};
      legs_[1] = {task_ == kRestockA ? kZoneFeederA : kZoneFeederB, rng->Uniform(config_.load_s)};
      n_legs_ = 2;
      break;
    case kCloseLidL:
    case kCloseLidR:
      legs_[0] = {task_ == kCloseLidL ? kZoneSlotL : kZoneSlotR, rng->Uniform(config_.close_lid_s)};
      n_legs_ = 1;
      break;
    case kBringBoxL:
    case kBringBoxR:
      legs_[0] = {kZoneBoxStack, rng->Uniform(config_.pick_s)};
      legs_[1] = {task_ == kBringBoxL ? kZoneSlotL : kZoneSlotR, rng->Uniform(config_.place_box_s)};
      n_legs_ = 2;
      break;
    default:
      legs_[0] = {kZoneDesk, rng->Uniform(config_.desk_s)};
      n_legs_ = 1;
      break;
  }
  speed_ = rng->Uniform(config_.walk_speed);
  leg_ = 0;
  walking_ = true;
  work_left_ = legs_[0].work_s;
}

void Human::Hold(int zone, double seconds) {
  pos_ = HumanZonePoint(zone);
  vel_ = {0, 0};
  task_ = kDeskWork;
  legs_[0] = {zone, seconds};
  n_legs_ = 1;
  leg_ = 0;
  walking_ = false;
  work_left_ = seconds;
}

bool Human::Finish(ProcessState* s) {
  ProcessState before = *s;
  switch (task_) {
    case kRestockA:
    case kRestockB:
      process_->Restock(s, task_ - kRestockA);
      break;
    case kCloseLidL:
    case kCloseLidR:
      process_->CloseLid(s, task_ - kCloseLidL);
      break;
    case kBringBoxL:
    case kBringBoxR:
      process_->BringEmptyBox(s, task_ - kBringBoxL);
      break;
    default:
      break;
  }
  return before.feeder != s->feeder || before.slot[0].closed != s->slot[0].closed ||
         before.slot[1].closed != s->slot[1].closed ||
         before.slot[0].present != s->slot[0].present ||
         before.slot[1].present != s->slot[1].present;
}

bool Human::Step(double dt, ProcessState* state, Rng* rng) {
  bool changed = false;
  for (int guard = 0; dt > 0 && guard < 64; ++guard) {
    if (walking_) {
      auto goal = HumanZonePoint(legs_[leg_].zone);
      double dx = goal[0] - pos_[0], dy = goal[1] - pos_[1];
      double dist = std::sqrt(dx * dx + dy * dy);
      double reach = speed_ * dt;
      if (dist <= reach) {
        pos_ = goal;
        vel_ = {0, 0};
        walking_ = false;
        dt -= dist / speed_;
      } else {
        vel_ = {speed_ * dx / dist, speed_ * dy / dist};
        pos_[0] += vel_[0] * dt;
        pos_[1] += vel_[1] * dt;
        dt = 0;
      }
      continue;
    }
    if (work_left_ > dt) {
      work_left_ -= dt;
      break;
    }
    dt -= work_left_;
    if (leg_ + 1 < n_legs_) {
      ++leg_;
      work_left_ = legs_[leg_].work_s;
      walking_ = true;
    } else {
      changed |= Finish(state);
      StartTask(*state, rng);
    }
  }
  return changed;
}

int Human::RemainingRoute(int zones[2]) const {
  int n = 0;
  for (int i = leg_; i < n_legs_; ++i) zones[n++] = legs_[i].zone;
  return n;
}

double Human::TaskTimeLeft() const {
  double t = 0;
  std::array<double, 2> p = pos_;
  for (int i = leg_; i < n_legs_; ++i) {
    if (i > leg_ || walking_) {
      auto g = HumanZonePoint(legs_[i].zone);
      t += std::hypot(g[0] - p[0], g[1] - p[1]) / speed_;
      p = g;
    }
    t += (i == leg_ && !walking_) ? work_left_ : legs_[i].work_s;
  }
  return t;
}

}  // namespace hrc
