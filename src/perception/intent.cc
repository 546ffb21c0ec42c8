#include "hrc/perception/intent.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace hrc {
namespace {

// no zone's belief falls below this (a wrong turn of the evidence can be recovered from)
constexpr double kBeliefFloor = 1e-6;

double Mid(const Range& r) { return 0.5 * (r.min + r.max); }

double Distance(const Point2& a, const Point2& b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

// normalizes the first `n` entries of `b` (the cell's zones)
void Normalize(ZoneBelief* b, int n) {
  double total = 0;
  for (int z = 0; z < n; ++z) total += (*b)[z];
  if (!(total > 0)) {  // no evidence left: uniform
    std::fill(b->begin(), b->begin() + n, 1.0);
    total = n;
  }
  double floored = 0;
  for (int z = 0; z < n; ++z) floored += (*b)[z] = std::max((*b)[z] / total, kBeliefFloor);
  for (int z = 0; z < n; ++z) (*b)[z] /= floored;
}

}  // namespace

IntentFilter::IntentFilter(const PerceptionConfig& config, const HumanConfig& nominal,
                           const Process& process, const CellLayout& layout)
    : config_(config),
      human_(nominal),
      nominal_(nominal, process, layout),
      layout_(layout),
      cell_(&process.cell()),
      nz_(process.cell().num_zones()),
      nt_(process.cell().num_tasks()) {
  // the nominal per-task weights: each weight group's midpoint
  const auto& table = cell_->tasks();
  for (int t = 0; t < nt_; ++t) weight_[t] = Mid(nominal_.WeightRange(t));
  // the mean work time at each zone, over the task legs that work there (weighted)
  std::array<double, kMaxZones> total{};
  for (int t = 0; t < nt_; ++t) {
    for (int k = 0; k < Legs(t); ++k) {
      const int zone = table[t].legs[k].zone;
      mean_work_[zone] += weight_[t] * Mid(nominal_.WorkRange(t, k));
      total[zone] += weight_[t];
    }
  }
  for (int z = 0; z < nz_; ++z) {
    if (total[z] > 0) mean_work_[z] /= total[z];
  }
  walk_speed_ = std::max(0.1, Mid(nominal.walk_speed));
}

ZoneBelief IntentFilter::Prior(const ProcessState& line, int left_zone) const {
  double w[kMaxTasks];
  nominal_.TaskWeights(line, weight_, w);
  const auto& table = cell_->tasks();
  ZoneBelief prior{};
  // a task that continues after `left_zone`: its next leg (weighted as when it was chosen,
  // or by the nominal weights if the line has changed since)
  for (const auto* weights : {static_cast<const double*>(w), weight_.data()}) {
    for (int t = 0; t < nt_; ++t) {
      for (int k = 0; k + 1 < Legs(t); ++k) {
        if (table[t].legs[k].zone == left_zone) prior[table[t].legs[k + 1].zone] += weights[t];
      }
    }
    double sum = 0;
    for (double v : prior) sum += v;
    if (sum > 0) break;
  }
  // else a new task: its first leg
  double total = 0;
  for (double v : prior) total += v;
  if (total == 0) {
    for (int t = 0; t < nt_; ++t) prior[table[t].legs[0].zone] += w[t];
  }
  if (left_zone >= 0) prior[left_zone] = 0;
  total = 0;
  for (double v : prior) total += v;
  for (int z = 0; z < nz_; ++z) {
    prior[z] = total > 0 ? prior[z] / total : (z == left_zone ? 0.0 : 1.0 / (nz_ - 1));
  }
  return prior;
}

void IntentFilter::Reset(double t, const ProcessState& line, IntentState* s) const {
  *s = IntentState();  // forgets the stays of the previous episode (the operator may change)
  s->t = t;
  s->left_zone = cell_->start_zone();
  s->belief = Prior(line, cell_->start_zone());
}

void IntentFilter::Update(double t, const ProcessState& line, const TrackerView& view,
                          IntentState* s) const {
  const double dt = std::max(0.0, t - s->t);
  s->t = t;
  const double speed = std::hypot(view.velocity[0], view.velocity[1]);
  // the nearest zone, if the human is within reach of its work point
  int near = kZoneNone;
  double near_d = config_.intent_zone_radius;
  for (int z = 0; z < nz_; ++z) {
    const double d = Distance(view.position, layout_.zone[z]);
    if (d < near_d) near = z, near_d = d;
  }
  // working at a zone: until the human is measured outside its radius or clearly walking
  // (twice the stop speed: the speed of a standing human is noisy); arriving: slow and near a zone
  bool working =
      s->standing_zone != kZoneNone &&
      Distance(view.position, layout_.zone[s->standing_zone]) < config_.intent_zone_radius &&
      speed < 2 * config_.intent_stop_speed;
  if (working) {
    s->standing_s += dt;
  } else if (s->standing_zone == kZoneNone && speed < config_.intent_stop_speed) {
    if (near == kZoneNone) return;  // standing between zones: no evidence
    s->standing_zone = near;
    s->standing_s = 0;
    working = true;
  }
  if (working) {
    if (view.fresh) {
      const double r2 = config_.intent_zone_radius * config_.intent_zone_radius;
      for (int z = 0; z < nz_; ++z) {
        const double d = Distance(view.position, layout_.zone[z]);
        s->belief[z] *= std::exp(-d * d / (2 * r2));
      }
      Normalize(&s->belief, nz_);
    }
    return;
  }
  // walking: a human who has just left a zone heads for what may follow it
  const ZoneBelief prior =
      Prior(line, s->standing_zone != kZoneNone ? s->standing_zone : s->left_zone);
  if (s->standing_zone != kZoneNone) {
    // a stay has ended: remember it
    StayRecord& seen = s->seen;
    const int z = s->standing_zone;
    seen.stays[z][seen.count[z] % kStayMemory] = s->standing_s;
    ++seen.count[z];
    s->left_zone = s->standing_zone;
    s->standing_zone = kZoneNone;
    s->standing_s = 0;
    s->belief = prior;
  }
  // the goal may change while walking
  const double h = 1 - std::exp(-config_.intent_switch_rate * dt);
  for (int z = 0; z < nz_; ++z) s->belief[z] = (1 - h) * s->belief[z] + h * prior[z];
  // the heading: a walking human heads for its goal (von Mises noise)
  if (view.fresh && config_.intent_kappa > 0 && speed > 1e-6) {
    const double hx = view.velocity[0] / speed, hy = view.velocity[1] / speed;
    for (int z = 0; z < nz_; ++z) {
      const double dx = layout_.zone[z][0] - view.position[0];
      const double dy = layout_.zone[z][1] - view.position[1];
      const double d = std::hypot(dx, dy);
      // arriving: the heading says nothing (the zone just left it does: the human walks away)
      if (d < config_.intent_zone_radius) continue;
      const double cosine = (hx * dx + hy * dy) / d;
      s->belief[z] *= std::exp(config_.intent_kappa * (cosine - 1));
    }
  }
  Normalize(&s->belief, nz_);
}

std::vector<IntentFilter::Candidate> IntentFilter::Candidates(int zone, int left_zone,
                                                              const ProcessState& line) const {
  // a continuation of a task that visited left_zone first, else a task's first leg, else any
  // (the filter may have missed a stop)
  double w[kMaxTasks];
  nominal_.TaskWeights(line, weight_, w);
  const auto& table = cell_->tasks();
  std::vector<Candidate> found;
  for (int pass = 0; pass < 3 && found.empty(); ++pass) {
    for (int t = 0; t < nt_; ++t) {
      for (int k = 0; k < Legs(t); ++k) {
        if (table[t].legs[k].zone != zone) continue;
        const bool continues = k > 0 && table[t].legs[k - 1].zone == left_zone;
        if ((pass == 0 && continues) || (pass == 1 && k == 0) || pass == 2) {
          found.push_back({t, k, w[t] > 0 ? w[t] : weight_[t]});
        }
      }
    }
  }
  if (found.empty()) found.push_back({cell_->idle_task(), 0, 1.0});  // a zone no task works at
  return found;
}

IntentFilter::Stay IntentFilter::NominalStay(int zone, int left_zone, double spent,
                                             const ProcessState& line) const {
  const auto& table = cell_->tasks();
  // after the task's last leg at `zone`, the next task may start there too (desk work after
  // desk work): the expected extra stay is that task's work there, weighted by its chance
  // (one_leg: a task that may go on there, walk_on: one that then walks on). It counts that one
  // task only, as the line changes meanwhile: a chain of desk tasks under today's line state
  // overstated long stays threefold (docs/experiments.md, issue 27)
  double w[kMaxTasks];
  nominal_.TaskWeights(line, weight_, w);
  double total = 0, one_leg = 0, walk_on = 0;
  for (int t = 0; t < nt_; ++t) total += w[t];
  for (int t = 0; t < nt_ && total > 0; ++t) {
    if (table[t].legs[0].zone != zone || w[t] == 0) continue;
    const double m = w[t] / total * Mid(nominal_.WorkRange(t, 0));
    (Legs(t) == 1 ? one_leg : walk_on) += m;
  }
  const double extra = one_leg + walk_on;
  // each candidate leg weighed by the chance that its work lasts longer than `spent`
  double sum = 0, weight = 0, prior_sum = 0, prior_weight = 0;
  for (const Candidate& c : Candidates(zone, left_zone, line)) {
    const Range& r = nominal_.WorkRange(c.task, c.leg);
    const bool last = c.leg + 1 == Legs(c.task);
    // a stay longer than a one-leg task allows is several: the current one began later
    double s = spent;
    if (Legs(c.task) == 1 && last && one_leg > 0) {
      const double mid = std::max(Mid(r), 1e-3);
      for (int guard = 0; s > r.max && guard < 1000; ++guard) s -= mid;
      s = std::max(0.0, s);
    }
    const double survive =
        r.max > r.min ? std::clamp((r.max - s) / (r.max - r.min), 0.0, 1.0) : (s < r.max ? 1 : 0);
    const double residual = std::max(0.0, 0.5 * (std::max(r.min, s) + r.max) - s);
    const double stay = residual + (last ? extra : 0.0);
    sum += c.weight * survive * stay;
    weight += c.weight * survive;
    prior_sum += c.weight * (last ? extra : 0.0);
    prior_weight += c.weight;
  }
  // no candidate lasts this long: the work is over, only further tasks may keep the human
  Stay out;
  out.survive = prior_weight > 0 ? weight / prior_weight : 0.0;
  if (weight > 0) {
    out.expected = sum / weight;
  } else {
    out.expected = prior_weight > 0 ? prior_sum / prior_weight : 0.0;
  }
  return out;
}

double IntentFilter::ExpectedStay(int zone, int left_zone, double spent,
                                  const ProcessState& line) const {
  return NominalStay(zone, left_zone, spent, line).expected;
}

double IntentFilter::AdaptiveStay(int zone, int left_zone, double spent, const ProcessState& line,
                                  const StayRecord& seen) const {
  const Stay nominal = NominalStay(zone, left_zone, spent, line);
  // the remembered stays that lasted longer than `spent`
  const int n = std::min(seen.count[zone], kStayMemory);
  double longer = 0, rest = 0;
  for (int k = 0; k < n; ++k) {
    const double d = seen.stays[zone][k];
    if (d > spent) longer += 1, rest += d - spent;
  }
  const double w = config_.intent_adapt_weight * nominal.survive;
  if (longer + w <= 0) return nominal.expected;
  return (w * nominal.expected + rest) / (w + longer);
}

double IntentFilter::Leave(const IntentState& s, int zone, double spent,
                           const ProcessState& line) const {
  switch (config_.intent_leave_model) {
    case LeaveModel::kMean:
      return std::max(0.0, mean_work_[zone] - spent);
    case LeaveModel::kConditional:
      return ExpectedStay(zone, s.left_zone, spent, line);
    case LeaveModel::kAdaptive:
      return AdaptiveStay(zone, s.left_zone, spent, line, s.seen);
  }
  return 0;
}

void IntentFilter::SampleHuman(const IntentState& s, const ProcessState& line,
                               HumanState* h) const {
  const bool standing = s.standing_zone != kZoneNone;
  const int zone = standing ? s.standing_zone : h->rng.Categorical(s.belief.data(), nz_);
  const auto& table = cell_->tasks();
  const std::vector<Candidate> found = Candidates(zone, s.left_zone, line);
  std::vector<double> weights;
  for (const Candidate& c : found) weights.push_back(c.weight);
  const Candidate& c = found[h->rng.Categorical(weights.data(), static_cast<int>(weights.size()))];
  const TaskDef& def = table[c.task];
  h->task = c.task;
  h->num_legs = Legs(c.task);
  for (int k = 0; k < h->num_legs; ++k) {
    h->legs[k] = {def.legs[k].zone, h->rng.Uniform(nominal_.WorkRange(c.task, k))};
  }
  h->leg = c.leg;
  h->walking = !standing;
  h->work_left = h->legs[c.leg].work_s;
  if (standing) {
    // the work time given the time already spent: uniform over what the range still allows
    const Range& r = nominal_.WorkRange(c.task, c.leg);
    double spent = s.standing_s;
    // a stay longer than one task allows at a zone where a task starts and ends (desk work
    // after desk work) is several tasks: the current one began after whole earlier draws
    if (h->num_legs == 1 && r.max > 0) {
      for (int guard = 0; spent > r.max && guard < 1000; ++guard) spent -= h->rng.Uniform(r);
      spent = std::max(0.0, spent);
    }
    const double lo = std::max(r.min, spent), hi = std::max(r.max, spent);
    h->legs[c.leg].work_s = h->rng.Uniform(Range{lo, hi});
    h->work_left = h->legs[c.leg].work_s - spent;
  }
}

IntentEstimate IntentFilter::Estimate(const IntentState& s, const TrackerView& view,
                                      const ProcessState& line) const {
  IntentEstimate e;
  e.belief = s.belief;
  e.standing_zone = s.standing_zone;
  e.standing_s = s.standing_s;
  // what follows the target: the prior after each zone, weighted by the belief in it
  for (int z = 0; z < nz_; ++z) {
    if (s.belief[z] < 1e-3) continue;
    const ZoneBelief after = Prior(line, z);
    for (int k = 0; k < nz_; ++k) e.next[k] += s.belief[z] * after[k];
  }
  Normalize(&e.next, nz_);
  const IntentTimes times = Times(s, view, line);
  e.arrive_s = times.arrive_s;
  e.leave_s = times.leave_s;
  return e;
}

IntentTimes IntentFilter::Times(const IntentState& s, const TrackerView& view,
                                const ProcessState& line) const {
  IntentTimes t;
  if (s.standing_zone != kZoneNone) {
    t.leave_s = Leave(s, s.standing_zone, s.standing_s, line);
    return t;
  }
  // walking: the arrival at each likely target, then the whole stay there (the mean model
  // counts every zone)
  const bool skip_unlikely = config_.intent_leave_model != LeaveModel::kMean;
  const double speed = std::max(walk_speed_, std::hypot(view.velocity[0], view.velocity[1]));
  for (int z = 0; z < nz_; ++z) {
    const double arrive = Distance(view.position, layout_.zone[z]) / speed;
    t.arrive_s += s.belief[z] * arrive;
    if (skip_unlikely && s.belief[z] < 1e-3) continue;
    t.leave_s += s.belief[z] * (arrive + Leave(s, z, 0, line));
  }
  return t;
}

}  // namespace hrc
