// The scheduling environment: decision events, validity mask, observation, reward and episode
// statistics on top of the twin (docs/DESIGN.md#the-decision-process).
#ifndef HRC_ENV_ENV_H_
#define HRC_ENV_ENV_H_

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hrc/env/observation.h"
#include "hrc/twin/twin.h"

namespace hrc {

// What one decision step did, beyond observation and reward.
struct StepInfo {
  double duration_s = 0;  // simulated seconds the step took
  int halts = 0;
  double halted_s = 0;
  double slowed_s = 0;
  double proximity_s = 0;
  bool success = false;        // the order is complete
  bool physics_fault = false;  // the dynamic simulation diverged; the episode was truncated
  bool redundant_tool_change = false;
  bool needless_wait = false;
};

struct ResetResult {
  Observation obs;
  ActionMask action_mask;
};

struct StepResult {
  Observation obs;
  ActionMask action_mask;  // valid actions at the next decision
  double reward = 0;
  bool terminated = false;  // success, or a halt where env.terminate_on_halt is set
  bool truncated = false;   // time limit or physics fault
  StepInfo info;
};

// Goal-inference accuracy (tracked mode): control ticks binned by the seconds until the human
// reaches its true target zone (kIntentBinS wide, the last walking bin open-ended), and one bin
// for ticks where the human works at its zone.
inline constexpr double kIntentBinS = 0.5;
inline constexpr int kIntentWalkBins = 10;                 // [0, 0.5) ... [4.5, inf) s
inline constexpr int kIntentWorkingBin = kIntentWalkBins;  // working at the target zone
inline constexpr int kIntentBins = kIntentWalkBins + 1;
struct IntentBin {
  long ticks = 0;
  long top1 = 0;         // the filter's most likely zone was the true target
  double posterior = 0;  // sum of the posterior of the true target
  // Returns the share of ticks with the true target most likely, and its mean posterior (0
  // without ticks).
  double top1_rate() const { return ticks ? double(top1) / ticks : 0.0; }
  double mean_posterior() const { return ticks ? posterior / ticks : 0.0; }
};

template <typename V>
void Fields(V& v, IntentBin& s) {
  v(s.ticks, s.top1, s.posterior);
}

// Goal-filter calibration (tracked mode): the filter's stated probabilities and times against
// what happened. Reliability: at every control tick while the human walks, each zone's
// posterior (binned by its value, kReliabilityBins wide bins of [0, 1]) and whether that zone
// was the true target. Arrival (while the human walks) and departure (while it works at its
// zone): the filter's expected seconds until the human reaches its target / leaves its zone,
// binned by that prediction, against the seconds it then took. A tick's observed time is known
// only when the walk or the stay ends; the ticks of one that has not ended yet wait in `pending`
// (as a count and a sum of tick times per bin) and those still pending at the episode's end
// are left out (censored).
inline constexpr int kReliabilityBins = 10;
inline constexpr int kTimeBins = 10;
inline constexpr double kArrivalBinS = 0.5;  // predicted arrival [0, 0.5) ... [4.5, inf) s
inline constexpr double kDepartureBinS = 5;  // predicted departure [0, 5) ... [45, inf) s
struct ProbabilityBin {
  long count = 0;
  double predicted = 0;  // sum of the predicted probabilities
  long hits = 0;         // of which the zone was the true target
};
struct TimeBin {
  long count = 0;
  double predicted = 0;  // sum of the predicted seconds
  double observed = 0;   // sum of the seconds it took
  double tick_t = 0;     // pending: sum of the ticks' times
};
struct FilterCalibration {
  std::array<ProbabilityBin, kReliabilityBins> zone{};
  std::array<TimeBin, kTimeBins> arrival{}, departure{};
  std::array<TimeBin, kTimeBins> pending{};  // of the walk or stay now in progress
  bool walking = false;                      // the human walked at the last tick
};

template <typename V>
void Fields(V& v, ProbabilityBin& s) {
  v(s.count, s.predicted, s.hits);
}
template <typename V>
void Fields(V& v, TimeBin& s) {
  v(s.count, s.predicted, s.observed, s.tick_t);
}
template <typename V>
void Fields(V& v, FilterCalibration& s) {
  v(s.zone, s.arrival, s.departure, s.pending, s.walking);
}

// Per-episode statistics (docs/DESIGN.md#evaluation-metrics).
struct EpisodeStats {
  double sim_s = 0;
  int halts = 0;
  double halted_s = 0;
  double slowed_s = 0;
  double min_separation_m = 0;
  int waits = 0;
  double wait_s = 0;
  int tool_changes = 0;
  int redundant_tool_changes = 0;
  int needless_waits = 0;
  int decisions = 0;
  int productive_actions = 0;
  // Opposite Side Tasking: of the productive actions started while the human works (stands) at a
  // bench zone (a feeder or a box slot), those whose first work point is on the other half of the
  // bench (x sign) from the human
  int bench_actions = 0;
  int opposite_side_actions = 0;
  std::array<IntentBin, kIntentBins> intent{};  // tracked mode only
  double episode_return = 0;
  bool success = false;
  bool physics_fault = false;
  long physics_steps = 0;
  long ticks = 0;
};

template <typename V>
void Fields(V& v, EpisodeStats& s) {
  v(s.sim_s, s.halts, s.halted_s, s.slowed_s, s.min_separation_m, s.waits, s.wait_s, s.tool_changes,
    s.redundant_tool_changes, s.needless_waits, s.decisions, s.productive_actions, s.bench_actions,
    s.opposite_side_actions, s.intent, s.episode_return, s.success, s.physics_fault,
    s.physics_steps, s.ticks);
}

// Returns the smallest horizontal distance between the human (its volume now, and along the
// rest of its task's route) and the robot's path through the work points of `plan` (a plan of
// the twin's current state), m. Large for a plan without work points (Wait).
double ActionClearance(const Twin& twin, const MotionPlan& plan);

// What the cell perceives of the human in tracked mode (unused in oracle mode).
struct PerceptionState {
  TrackerState tracker;
  IntentState intent;
  bool fresh = false;  // a measurement arrived at the last tick
};

template <typename V>
void Fields(V& v, PerceptionState& s) {
  v(s.tracker, s.intent, s.fresh);
}

// One control tick of tracked perception as a cell controller streams it to hrc_serve
// (POST /v1/track): its time, the measurements that arrived at it and the line state after it.
struct PerceptionTick {
  double t = 0;
  int first_arrived = 0, num_arrived = 0;  // a range of PerceptionLog::arrived
  ProcessState line;
};

// The ticks of tracked perception since the last decision.
struct PerceptionLog {
  std::vector<PerceptionTick> ticks;
  std::vector<Measurement> arrived;
  void clear() { ticks.clear(), arrived.clear(); }
};

// The environment's state besides the twin's: the perception's and the decision process's.
struct EnvLogic {
  PerceptionState perception;
  EpisodeStats stats;
  int last_action = -1;
  double last_duration = 0;
  double idle_since = 0;
  bool done = false;
  FilterCalibration calibration;  // tracked mode: the goal filter's record of the episode
  // tracked mode, curriculum (learner.intent_curriculum_steps): the episode's perceived human
  // fields hold the truth instead of the tracker's report and the filter's estimate
  bool truth_fields = false;
};

template <typename V>
void Fields(V& v, EnvLogic& s) {
  v(s.perception, s.stats, s.last_action, s.last_duration, s.idle_since, s.done);
  if (v.version() >= 2) v(s.calibration);   // field format 2 on
  if (v.version() >= 3) v(s.truth_fields);  // 3 on
}

// An environment's complete state: the twin's and its own.
struct EnvState {
  TwinState twin;
  EnvLogic logic;
};

// Writes `state` as bytes (for checkpoints), field by field under the environment state's tag
// and version (hrc/base/formats.h), and reads it back (throws std::invalid_argument naming the
// tag and versions for bytes of a format this build does not read); also reads the legacy tag
// v2 (ReadEnvLogicV2).
std::string EnvStateToBytes(const EnvState& state);
EnvState EnvStateFromBytes(const mjModel* m, const std::string& bytes);

class ByteReader;

// The legacy reader of environment state tag v2 (d9e08bf; hrc/base/formats.h): reads, after the
// tag and the twin state, EnvLogic's members as the writing build's memory (valid for builds of
// the same layout), and returns the logic.
EnvLogic ReadEnvLogicV2(ByteReader* r);
// The legacy reader of the run state's episode window under run state tags v1 and v2 (814bfff,
// 6f6735c; hrc/base/formats.h): its count and the EpisodeStats as the writing build's memory.
std::vector<EpisodeStats> ReadEpisodeWindowRaw(ByteReader* r);

// One environment: a twin plus the decision process. Reset/Step as in Gym; not thread-safe.
class Env {
 public:
  Env(std::shared_ptr<const CellModel> cell, std::shared_ptr<const Planner> planner,
      const Config& config);

  // Starts an episode from `seed` and returns the first observation and action mask.
  ResetResult Reset(uint64_t seed);

  // Runs `action` to its decision event. `action` must be valid (throws std::invalid_argument).
  StepResult Step(int action);

  // Tracked mode, a curriculum from oracle to tracked fields: each later episode's perceived
  // human fields hold the truth (TrueIntent) with probability `share` in [0, 1] (drawn from the
  // episode's seed, so the same seeds make the same choice), else the tracker's and the filter's.
  // Default 0. Not part of the state: the trainer sets it before each rollout.
  void set_truth_share(double share) { truth_share_ = share; }
  // Returns whether this episode's perceived fields hold the truth.
  bool truth_fields() const { return s_.truth_fields; }
  // Returns the goal-inference estimate the human FSM's truth makes (what a perfect filter would
  // say): the true target surely, the true next zone if the task goes on (else the filter's
  // prior after the target), the seconds to arrival at the walk's speed, the work left, and the
  // seconds worked at the zone.
  IntentEstimate TrueIntent() const;

  // Returns the current validity mask.
  ActionMask action_mask() const { return twin_.process().Mask(twin_.state()); }

  // Returns the motion plan `action` would follow at the current decision. Computed once per
  // decision (shared by the step, the policies and the statistics).
  const MotionPlan& Plan(int action) const;

  // Returns ActionClearance of `action` at the current decision, computed once per decision.
  double Clearance(int action) const;

  // Writes the complete state into `out` (reusing its memory); the environment is unchanged.
  void Snapshot(EnvState* out) const;
  EnvState Snapshot() const;

  // Restores an exact copy of `state` (see Twin::Restore).
  void Restore(const EnvState& state);

  // Restores `state` with a new human future (see Twin::Fork).
  void Fork(const EnvState& state, uint64_t human_seed);

  // Returns the observation of the current state (ObsDim(perception.mode) floats).
  Observation Observe() const;
  // Writes the observation into `out` (obs_dim floats) and, if given, its raw values (before
  // normalization and clipping) into `raw_out`.
  void Observe(float* out, double* raw_out = nullptr) const;
  int obs_dim() const { return ObsDim(twin_.process().cell(), config_.perception.mode); }
  // Returns the number of actions of the cell.
  int num_actions() const { return twin_.process().num_actions(); }
  // Returns the cell description.
  const Cell& cell() const { return twin_.process().cell(); }
  // Writes the oracle layout's observation (ObsDim(PerceptionMode::kOracle) floats) whatever
  // perception.mode is: the privileged fields an asymmetric critic reads in training.
  void ObserveOracle(float* out) const;

  // Returns what the tracker reports and the goal-inference estimate now (tracked mode; in
  // oracle and seed mode the tracker and filter do not run and these hold their reset values).
  TrackerView tracker_view() const;
  IntentEstimate intent_estimate() const;
  // Returns the goal-inference filter (tracked mode runs it every tick).
  const IntentFilter& intent_filter() const { return intent_; }
  const PerceptionState& perception() const { return s_.perception; }
  // Returns the ticks of tracked perception since the last decision (Reset or Step): what a
  // remote policy streams to hrc_serve's goal filter. Empty in oracle mode; a trace, not part
  // of the state (Restore and Fork clear it).
  const PerceptionLog& perception_log() const { return log_; }

  // Returns what the oracle observation is built from now (for raw-range checks and tools;
  // Observe() adds the tracker's report and the goal-inference estimate in tracked mode).
  ObsContext obs_context() const;

  const EpisodeStats& stats() const { return s_.stats; }
  // Returns the goal filter's calibration record of the episode so far (tracked mode; empty
  // otherwise).
  const FilterCalibration& calibration() const { return s_.calibration; }
  const Twin& twin() const { return twin_; }
  // For tests and what-if scenarios; the decision's cached plans are dropped.
  Twin& mutable_twin() {
    ClearPlans();
    return twin_;
  }
  bool done() const { return s_.done; }

  // Called after every control tick (e.g. by the renderer); must not change the twin.
  std::function<void(const Twin&)> on_tick;

 private:
  void RunTicksWhile(const std::function<bool()>& keep_going);
  // tracked mode: the tracker and the goal-inference filter follow the tick just run
  void Perceive();
  // tracked mode: adds the tick to the filter calibration (EnvLogic::calibration)
  void Calibrate(const IntentTimes& times);
  void ClearPlans() const { planned_.fill(false), measured_.fill(false); }

  Config config_;
  Twin twin_;
  Tracker tracker_;
  IntentFilter intent_;
  EnvLogic s_;  // with the twin's state, everything that determines the future
  PerceptionLog log_;
  double truth_share_ = 0;  // set_truth_share

  // derived from the state at the current decision, computed on first use
  mutable std::array<MotionPlan, kMaxActions> plans_;
  mutable std::array<double, kMaxActions> clearance_{};
  mutable std::array<bool, kMaxActions> planned_{}, measured_{};
};

// Builds the cell, the planner and one environment of `config`, so that what they refuse is
// refused now, before a command makes any folder or output or does any work: an MJCF that
// cannot be loaded or does not fit the twin, a robot that cannot reach the layout, a stopping
// table or human trace that cannot be read or does not fit the config (e.g. measured with
// another ssm.t_stop or payload mass). Throws ConfigError or ModelError naming the file or key.
void CheckEnvironment(const Config& config);

}  // namespace hrc

#endif  // HRC_ENV_ENV_H_
