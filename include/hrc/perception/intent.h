// Goal inference: an online Bayesian filter that turns a tracked human trajectory into a
// posterior over the zone the human is heading for (or works at) and estimates of when it will
// arrive and leave (docs/DESIGN.md#perception). Its state is a value (IntentState); the filter
// is immutable. It knows the cell's zones, the task table's structure (which zones a task visits,
// in which order) and a prior: the config's nominal task weights and durations (midpoints of
// their ranges), never the episode's draws.
#ifndef HRC_PERCEPTION_INTENT_H_
#define HRC_PERCEPTION_INTENT_H_

#include <array>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/perception/tracker.h"
#include "hrc/twin/human.h"
#include "hrc/twin/layout.h"
#include "hrc/twin/process.h"

namespace hrc {

// A distribution over the cell's zones (the first Cell::num_zones entries; the rest 0).
using ZoneBelief = std::array<double, kMaxZones>;

// The number of completed stays per zone the filter remembers (the latest ones).
inline constexpr int kStayMemory = 8;

// The stays the filter has seen end this episode: per zone the latest kStayMemory durations
// (a ring: the k-th stay at zone z is stays[z][k % kStayMemory]) and how many ended in all.
// The adaptive leave model (perception.intent_leave_model: adaptive) learns the operator from
// them; the filter records them whatever the model.
struct StayRecord {
  std::array<std::array<double, kStayMemory>, kMaxZones> stays{};
  std::array<int, kMaxZones> count{};
};

template <typename V>
void Fields(V& v, StayRecord& s) {
  v(s.stays, s.count);
}

// The filter's state.
struct IntentState {
  ZoneBelief belief{};            // posterior over the target zone, sums to 1
  int standing_zone = kZoneNone;  // the zone the human is taken to work at (none: walking)
  int left_zone = 0;              // the zone the human last left
  double standing_s = 0;          // s the human has stood at standing_zone
  double t = 0;                   // time of the last update
  StayRecord seen;                // the stays that have ended this episode
};

template <typename V>
void Fields(V& v, IntentState& s) {
  v(s.belief, s.standing_zone, s.left_zone, s.standing_s, s.t);
  if (v.version() >= 3) v(s.seen);  // the environment's field format 3 on
}

// What the filter estimates now.
struct IntentEstimate {
  ZoneBelief belief{};
  int standing_zone = kZoneNone;
  double arrive_s = 0;    // expected s until the human reaches its target zone (0 when there)
  double leave_s = 0;     // expected s until the human leaves its target zone
  ZoneBelief next{};      // posterior over the zone the human goes to after its target
  double standing_s = 0;  // s the human has worked at standing_zone (0 while walking)
};

// The filter's expected times (IntentEstimate's arrive_s and leave_s).
struct IntentTimes {
  double arrive_s = 0;  // expected s until the human reaches its target zone (0 when there)
  double leave_s = 0;   // expected s until the human leaves its target zone
};

// The goal-inference filter. Immutable; safe to share between threads.
class IntentFilter {
 public:
  // `nominal` (the config's human section, not an episode's draws) supplies the prior's
  // weights, durations, walking speed and line-state rule; `process` (which must outlive the
  // filter) the line's capacities.
  IntentFilter(const PerceptionConfig& config, const HumanConfig& nominal, const Process& process,
               const CellLayout& layout);

  // Starts an episode: the human is at the desk (where every episode starts) and the belief is
  // the prior of leaving it in line state `line`.
  void Reset(double t, const ProcessState& line, IntentState* s) const;

  // Updates the belief at time `t` (every control tick) from the tracker's report `view`:
  // the goal may switch while walking (towards the prior); a fresh measurement of a walking
  // human weighs each zone by how well its direction matches the heading; a standing human
  // near a zone is taken to work there; a human who starts walking from a zone is heading for
  // one of the zones the prior allows after it.
  void Update(double t, const ProcessState& line, const TrackerView& view, IntentState* s) const;

  // Returns the estimate of state `s` with the human as `view` reports it, in line state `line`
  // (the prior of what follows the target). Its arrive_s and leave_s are Times(s, view, line).
  IntentEstimate Estimate(const IntentState& s, const TrackerView& view,
                          const ProcessState& line) const;

  // Returns the prior over the next target zone for a human who has just left `left_zone` in
  // line state `line`: the next leg of a task that visits `left_zone` before its last leg, or
  // else the first zone of a new task, weighted by the nominal task weights under the line's
  // rule; never `left_zone` itself.
  ZoneBelief Prior(const ProcessState& line, int left_zone) const;

  // Draws, from the human's own stream `h->rng`, a hidden intent consistent with what the filter
  // state `s` knows in line state `line`, and writes it into `h` (its task, route, leg, walking
  // flag and work times; position, speed and weights stay): working at `s.standing_zone` for a
  // time drawn from its leg's nominal range given the `s.standing_s` already spent there (a
  // stay longer than the range at a zone where a one-leg task works, such as the desk, is a run
  // of such tasks: earlier ones are drawn and taken off), or
  // walking to a zone drawn from `s.belief`. The leg is the continuation of a task that visited
  // `s.left_zone` where one exists, else the first leg of a task drawn by the nominal weights
  // under the line's rule. The belief planner's forks (RolloutFuture::kBelief) use it, so they
  // plan on what a tracker can know instead of the human's true draws.
  void SampleHuman(const IntentState& s, const ProcessState& line, HumanState* h) const;

  // Returns the expected seconds until the human reaches its target zone (0 when there) and
  // until it leaves it, as Estimate does, without the rest of the estimate (what the filter's
  // calibration reads every control tick).
  IntentTimes Times(const IntentState& s, const TrackerView& view, const ProcessState& line) const;
  // Returns the nominal mean work time at `zone` (s).
  double MeanWork(int zone) const { return mean_work_[zone]; }
  // Returns the expected seconds until a human who has worked `spent` s at `zone` (having come
  // from `left_zone`) leaves it, in line state `line`, under the nominal work-time ranges
  // (perception.intent_leave_model: conditional): per leg that may work there (as SampleHuman
  // chooses them), the mean remaining work of a uniform range given `spent`, weighted by the
  // chance that the leg lasts that long, plus, after a task's last leg, the next task if it
  // starts at the same zone (desk work after desk work; a stay longer than a one-leg task
  // allows is counted as several).
  double ExpectedStay(int zone, int left_zone, double spent, const ProcessState& line) const;

  // Returns the expected seconds until the human leaves `zone` as ExpectedStay does, learned
  // from the operator's own stays there in `seen` (perception.intent_leave_model: adaptive): the
  // nominal model and the remembered stays are pooled as one distribution of stays, the nominal
  // one counting as perception.intent_adapt_weight stays, and the expectation is taken given
  // `spent`: (w P(W > s) E[W - s | W > s] + sum over remembered d > s of (d - s)) /
  // (w P(W > s) + #{d > s}), with P and E under the nominal model. Without remembered stays, or
  // when none lasted longer than `spent` and the nominal model says the work is over, it is
  // ExpectedStay.
  double AdaptiveStay(int zone, int left_zone, double spent, const ProcessState& line,
                      const StayRecord& seen) const;

 private:
  // a task leg that may work at a zone, with its weight under the line's rule
  struct Candidate {
    int task, leg;
    double weight;
  };
  // the legs that may work at `zone` for a human who came from `left_zone`
  std::vector<Candidate> Candidates(int zone, int left_zone, const ProcessState& line) const;
  // the nominal model's expected stay given `spent` and its chance of lasting beyond `spent`
  struct Stay {
    double expected = 0;  // s
    double survive = 0;   // P(W > spent) over the candidate legs
  };
  Stay NominalStay(int zone, int left_zone, double spent, const ProcessState& line) const;
  // the leave time of a human who has worked `spent` s at `zone`, under the configured model
  double Leave(const IntentState& s, int zone, double spent, const ProcessState& line) const;
  PerceptionConfig config_;
  HumanConfig human_;  // the nominal parameters (work time ranges)
  Human nominal_;      // the task table's line-state rule with the nominal parameters
  CellLayout layout_;
  std::array<double, kMaxTasks> weight_{};  // nominal per-task weights
  std::array<double, kMaxZones> mean_work_{};
  double walk_speed_ = 1;  // nominal mean walking speed
  const Cell* cell_;       // the process's
  int nz_, nt_;            // the cell's zones and tasks
  // the legs of task `t`
  int Legs(int t) const { return static_cast<int>(cell_->tasks()[t].legs.size()); }
};

}  // namespace hrc

#endif  // HRC_PERCEPTION_INTENT_H_
