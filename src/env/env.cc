#include "hrc/env/env.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "hrc/base/byte_io.h"
#include "hrc/base/formats.h"
#include "hrc/twin/cell_check.h"

namespace hrc {
namespace {

double PointSegment(const Point2& p, const Point2& a, const Point2& b) {
  double dx = b[0] - a[0], dy = b[1] - a[1];
  double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? std::clamp(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2, 0.0, 1.0) : 0;
  return std::hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

double Cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// distance between 2-D segments ab and cd
double SegmentSegment(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  double d1 = Cross(c, d, a), d2 = Cross(c, d, b), d3 = Cross(a, b, c), d4 = Cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return 0;
  }
  return std::min(
      {PointSegment(a, c, d), PointSegment(b, c, d), PointSegment(c, a, b), PointSegment(d, a, b)});
}

}  // namespace

double ActionClearance(const Twin& twin, const MotionPlan& plan) {
  if (plan.segments.empty()) return 1e9;
  const CellLayout& layout = twin.cell().layout();
  // the robot's path over the floor: from the rail now through the work points in order;
  // the human's: from where it stands along the rest of its task's route
  int route[2];
  const int n_route = twin.human().RemainingRoute(route);
  const double human_radius = layout.human_half[1];
  double best = 1e9;
  Point2 h0 = twin.human().position;
  for (int k = 0; k < n_route; ++k) {
    const Point2& h1 = twin.human_fsm().ZonePoint(route[k]);
    Point2 prev = {twin.rail_x(), layout.rail_y};
    for (const Segment& s : plan.segments) {
      if (s.place < 0) continue;
      const Point3& p3 = layout.place[s.place];
      Point2 p = {p3[0], p3[1]};
      best = std::min(best, SegmentSegment(prev, p, h0, h1));
      prev = p;
    }
    h0 = h1;
  }
  return std::max(0.0, best - human_radius);
}

std::string EnvStateToBytes(const EnvState& state) {
  ByteWriter w;
  PutFormatHeader(formats::kEnvState, &w);
  PutTwinState(state.twin, &w);
  FieldWriter fields(&w, formats::kEnvState.version);
  fields(state.logic);
  return w.bytes();
}

EnvState EnvStateFromBytes(const mjModel* m, const std::string& bytes) {
  ByteReader r(bytes, "environment state");
  EnvState state;
  if (GetFormatTag(formats::kEnvState, &r) < 0) {
    const uint32_t version = GetFormatVersion(formats::kEnvState, &r);
    state.twin = GetTwinState(m, &r);
    FieldReader fields(&r, version);
    fields(state.logic);
  } else {
    state.twin = GetTwinState(m, &r);
    state.logic = ReadEnvLogicV2(&r);  // the one legacy tag (formats.h)
  }
  if (!r.done()) r.Fail();
  return state;
}

Env::Env(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
         const Config& config)
    : config_(config),
      twin_(std::move(cell), std::move(planner), config),
      tracker_(config.perception),
      intent_(config.perception, config.human, twin_.process(), twin_.cell().layout()) {}

ResetResult Env::Reset(uint64_t seed) {
  if (config_.randomize.empty()) {
    twin_.Reset(seed);
  } else {
    // the episode's operator and SSM, drawn from the randomize ranges
    const Config drawn = DrawRandomized(config_, seed);
    twin_.Reset(seed, TwinConditions{drawn.human, drawn.ssm});
  }
  s_ = EnvLogic();
  log_.clear();
  // the tracker starts at the operator's known start; the filter from the line's prior
  if (config_.perception.mode == PerceptionMode::kTracked) {
    tracker_.Reset(seed, twin_.time(), twin_.human().position, &s_.perception.tracker);
    intent_.Reset(twin_.time(), twin_.state(), &s_.perception.intent);
    // the curriculum's draw: a stream of its own from the episode's seed
    if (truth_share_ > 0) {
      s_.truth_fields = Rng(seed ^ 0x74727574685f6669ULL).Uniform() < truth_share_;
    }
  }
  s_.stats.min_separation_m = twin_.separation();
  ClearPlans();
  return {Observe(), action_mask()};
}

const MotionPlan& Env::Plan(int action) const {
  if (!planned_[action]) {
    plans_[action] = twin_.PlanFor(action);
    planned_[action] = true;
  }
  return plans_[action];
}

double Env::Clearance(int action) const {
  if (!measured_[action]) {
    clearance_[action] = ActionClearance(twin_, Plan(action));
    measured_[action] = true;
  }
  return clearance_[action];
}

void Env::Snapshot(EnvState* out) const {
  twin_.Snapshot(&out->twin);
  out->logic = s_;
}

EnvState Env::Snapshot() const {
  EnvState out;
  Snapshot(&out);
  return out;
}

void Env::Restore(const EnvState& state) {
  twin_.Restore(state.twin);
  s_ = state.logic;
  log_.clear();
  ClearPlans();
}

void Env::Fork(const EnvState& state, uint64_t human_seed) {
  Restore(state);
  twin_.Fork(state.twin, human_seed);
}

TrackerView Env::tracker_view() const {
  return tracker_.View(s_.perception.tracker, twin_.time(), s_.perception.fresh);
}

IntentEstimate Env::intent_estimate() const {
  return intent_.Estimate(s_.perception.intent, tracker_view(), twin_.state());
}

ObsContext Env::obs_context() const {
  ObsContext c;
  c.twin = &twin_;
  c.last_action = s_.last_action;
  c.last_duration = s_.last_duration;
  c.idle_s = twin_.time() - s_.idle_since;
  c.line = &twin_.state();
  c.process = &twin_.process();
  return c;
}

Observation Env::Observe() const {
  Observation obs(obs_dim());
  Observe(obs.data());
  return obs;
}

void Env::Observe(float* out, double* raw_out) const {
  ObsContext context = obs_context();
  context.mode = config_.perception.mode;
  TrackerView view;
  IntentEstimate intent;
  // oracle and seed mode read the twin; tracked mode the tracker and the goal filter
  // (or, in a curriculum's truth episode, the human FSM's truth in their place)
  if (config_.perception.mode == PerceptionMode::kTracked) {
    if (s_.truth_fields) {
      const HumanState& h = twin_.human();
      view.position = h.position;
      view.velocity = h.velocity;
      view.measured_t = twin_.time();
      view.fresh = true;
      intent = TrueIntent();
    } else {
      view = tracker_view();
      intent = intent_.Estimate(s_.perception.intent, view, twin_.state());
    }
    context.tracker = &view;
    context.intent = &intent;
    context.rail_x = twin_.rail_x();
  }
  BuildObservation(context, out, raw_out);
}

IntentEstimate Env::TrueIntent() const {
  const HumanState& h = twin_.human();
  IntentEstimate e;
  const int target = h.target_zone();
  e.belief[target] = 1;
  const HumanLeg& leg = h.legs[h.leg];
  if (h.walking) {
    const Point2& p = twin_.human_fsm().ZonePoint(target);
    e.arrive_s = std::hypot(p[0] - h.position[0], p[1] - h.position[1]) / std::max(h.speed, 0.1);
    e.leave_s = e.arrive_s + leg.work_s;
  } else {
    e.standing_zone = target;
    e.leave_s = h.work_left;
    e.standing_s = std::max(0.0, leg.work_s - h.work_left);
  }
  if (h.leg + 1 < h.num_legs) {
    e.next[h.legs[h.leg + 1].zone] = 1;
  } else {
    e.next = intent_.Prior(twin_.state(), target);
  }
  return e;
}

void Env::ObserveOracle(float* out) const { BuildObservation(obs_context(), out, nullptr); }

void Env::Perceive() {
  if (config_.perception.mode != PerceptionMode::kTracked) return;
  const double t = twin_.time();
  const HumanState& h = twin_.human();
  PerceptionTick tick;
  tick.t = t;
  tick.first_arrived = static_cast<int>(log_.arrived.size());
  s_.perception.fresh = tracker_.Step(t, h.position, &s_.perception.tracker, &log_.arrived);
  tick.num_arrived = static_cast<int>(log_.arrived.size()) - tick.first_arrived;
  tick.line = twin_.state();
  log_.ticks.push_back(tick);
  const TrackerView view = tracker_.View(s_.perception.tracker, t, s_.perception.fresh);
  intent_.Update(t, twin_.state(), view, &s_.perception.intent);
  Calibrate(intent_.Times(s_.perception.intent, view, twin_.state()));
  // how well the filter knows the true target, by the seconds until the human reaches it
  const int target = h.target_zone();
  int bin = kIntentWorkingBin;
  if (h.walking) {
    const Point2& goal = twin_.human_fsm().ZonePoint(target);
    const double eta =
        std::hypot(goal[0] - h.position[0], goal[1] - h.position[1]) / std::max(h.speed, 1e-6);
    bin = std::min(kIntentWalkBins - 1, static_cast<int>(eta / kIntentBinS));
  }
  const ZoneBelief& b = s_.perception.intent.belief;
  IntentBin& out = s_.stats.intent[bin];
  ++out.ticks;
  const int zones = twin_.process().cell().num_zones();
  out.top1 += std::max_element(b.begin(), b.begin() + zones) - b.begin() == target;
  out.posterior += b[target];
}

void Env::Calibrate(const IntentTimes& times) {
  const double t = twin_.time();
  const HumanState& h = twin_.human();
  FilterCalibration& c = s_.calibration;
  // a walk or a stay ended: its ticks' observed times are known now
  if (h.walking != c.walking) {
    std::array<TimeBin, kTimeBins>& into = c.walking ? c.arrival : c.departure;
    for (int b = 0; b < kTimeBins; ++b) {
      TimeBin& p = c.pending[b];
      into[b].count += p.count;
      into[b].predicted += p.predicted;
      into[b].observed += p.count * t - p.tick_t;
      p = TimeBin{};
    }
    c.walking = h.walking;
  }
  const double predicted = h.walking ? times.arrive_s : times.leave_s;
  const double bin_s = h.walking ? kArrivalBinS : kDepartureBinS;
  // clamped before the cast: a float beyond int's range would be undefined behaviour
  TimeBin& p = c.pending[static_cast<int>(std::clamp(predicted / bin_s, 0.0, kTimeBins - 1.0))];
  ++p.count;
  p.predicted += predicted;
  p.tick_t += t;
  if (!h.walking) return;
  // reliability of the zone posterior while the human walks
  const int target = h.target_zone();
  for (int z = 0; z < twin_.process().cell().num_zones(); ++z) {
    const double q = s_.perception.intent.belief[z];
    ProbabilityBin& r =
        c.zone[std::min(kReliabilityBins - 1, static_cast<int>(q * kReliabilityBins))];
    ++r.count;
    r.predicted += q;
    r.hits += z == target;
  }
}

void Env::RunTicksWhile(const std::function<bool()>& keep_going) {
  const double limit = 60 * config_.env.time_limit_min;
  do {
    twin_.Tick();
    Perceive();
    if (on_tick) on_tick(twin_);
  } while (keep_going() && twin_.time() < limit && !twin_.physics_fault());
}

StepResult Env::Step(int action) {
  if (s_.done) throw std::logic_error("Env::Step called after the episode ended; call Reset");
  const ActionMask mask = action_mask();
  const Cell& cell = twin_.process().cell();
  if (action < 0 || action >= cell.num_actions() || !mask[action]) {
    throw std::invalid_argument("Env::Step: action " + std::to_string(action) + " (" +
                                cell.ActionName(action) + ") is not valid now");
  }
  log_.clear();
  const ProcessState before = twin_.state();
  const TwinCounters c0 = twin_.counters();
  const double t0 = twin_.time();
  const RewardConfig& w = config_.reward;
  StepResult r;

  // penalties judged at the decision
  bool productive_now = twin_.process().AnyProductive(before, before.tool());
  const ActionRole role = cell.action(action).role;
  if (role == ActionRole::kToolChange) {
    ++s_.stats.tool_changes;
    r.info.redundant_tool_change = productive_now;
  } else if (role == ActionRole::kWait) {
    ++s_.stats.waits;
    const double slow = twin_.ssm().SlowDistance();
    for (int a = 0; a < cell.num_actions() && !r.info.needless_wait; ++a) {
      r.info.needless_wait = cell.action(a).productive && mask[a] && Clearance(a) > slow;
    }
  } else {
    ++s_.stats.productive_actions;
    const MotionPlan& plan = Plan(action);
    const int zone = twin_.human().current_zone();
    const bool at_bench = zone != kZoneNone && cell.zones()[zone].bench;
    if (at_bench && !plan.segments.empty() && plan.segments[0].place >= 0) {
      const double px = twin_.cell().layout().place[plan.segments[0].place][0];
      const double hx = twin_.human().position[0];
      ++s_.stats.bench_actions;
      if (px * hx < 0) ++s_.stats.opposite_side_actions;
    }
  }

  if (role == ActionRole::kWait) {
    // conditional interrupt: the blocking zone is where the human is, or is heading
    const HumanState& h = twin_.human();
    const int blocking = h.current_zone() != kZoneNone ? h.current_zone() : h.target_zone();
    const double max_wait = config_.env.max_wait_s;
    RunTicksWhile([&] {
      if (twin_.time() - t0 >= max_wait) return false;
      if (h.current_zone() != blocking && h.target_zone() != blocking) return false;
      return action_mask() == mask;
    });
    s_.stats.wait_s += twin_.time() - t0;
  } else {
    Plan(action);
    planned_[action] = false;  // the plan moves into the twin
    twin_.StartAction(std::move(plans_[action]));
    RunTicksWhile([&] { return twin_.busy(); });
    if (cell.action(action).productive) s_.idle_since = twin_.time();
  }
  ClearPlans();  // a new decision

  // what the step did
  const ProcessState& after = twin_.state();
  const TwinCounters& c1 = twin_.counters();
  StepInfo& info = r.info;
  info.duration_s = twin_.time() - t0;
  info.halts = c1.halts - c0.halts;
  info.halted_s = c1.halted_s - c0.halted_s;
  info.slowed_s = c1.slowed_s - c0.slowed_s;
  info.proximity_s = c1.proximity_s - c0.proximity_s;
  info.success = twin_.process().OrderComplete(after);
  info.physics_fault = twin_.physics_fault();

  // reward: living penalty + progress + safety + penalties
  // the rewards' counts (kRewardKeys: pieces, boxes, crates)
  const auto counts_after = twin_.process().Counts(after);
  const auto counts_before = twin_.process().Counts(before);
  const int pieces = counts_after[0] - counts_before[0];
  const int boxes = counts_after[1] - counts_before[1];
  const int crates = counts_after[2] - counts_before[2];
  r.reward = w.w_time * info.duration_s + w.piece * pieces + w.box * boxes + w.crate * crates +
             (info.success ? w.order : 0);
  r.reward -= w.lambda * (info.proximity_s + w.halt_penalty * info.halts);
  if (info.redundant_tool_change) r.reward -= w.redundant_tool_change;
  if (info.needless_wait) r.reward -= w.needless_wait;
  const bool halt_end = config_.env.terminate_on_halt && info.halts > 0;
  if (halt_end) r.reward -= w.terminal_penalty;

  r.terminated = info.success || halt_end;
  r.truncated =
      !r.terminated && (twin_.time() >= 60 * config_.env.time_limit_min || info.physics_fault);
  s_.done = r.terminated || r.truncated;

  // episode statistics
  ++s_.stats.decisions;
  s_.stats.redundant_tool_changes += info.redundant_tool_change;
  s_.stats.needless_waits += info.needless_wait;
  s_.stats.episode_return += r.reward;
  s_.stats.sim_s = twin_.time();
  s_.stats.halts = c1.halts;
  s_.stats.halted_s = c1.halted_s;
  s_.stats.slowed_s = c1.slowed_s;
  s_.stats.min_separation_m = c1.min_separation;
  s_.stats.success = info.success;
  s_.stats.physics_fault = info.physics_fault;
  s_.stats.physics_steps = c1.physics_steps;
  s_.stats.ticks = c1.ticks;

  s_.last_action = action;
  s_.last_duration = info.duration_s;
  r.obs = Observe();
  r.action_mask = action_mask();
  return r;
}

void CheckEnvironment(const Config& config) {
  auto cell = CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const Planner>(cell, config.robot);
  Env env(cell, planner, config);
  // the actions with the description's own numbers, the order with the configuration's
  CheckActions(Process(cell->cell_ptr(), ProcessConfig{}));
  CheckOrder(env.twin().process());
}

}  // namespace hrc
