// Typed, validated configuration tree of HRC Twin, loaded from YAML.
#ifndef HRC_BASE_CONFIG_H_
#define HRC_BASE_CONFIG_H_

#include <array>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/range.h"

namespace hrc {

// Thrown for any bad configuration input; the message names the source, key and accepted range.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Physics { kDynamic, kKinematic };
// ssm.model: a constant S_p for a configured robot speed (continuous or staircase override), or
// S_p from the robot's current speed towards the human and its stopping model.
enum class SsmModel { kIso15066, kZones, kIso15066Speed };

struct EnvConfig {
  Physics physics = Physics::kKinematic;
  std::string cell;  // a cell description (docs/cells.md); empty: the embedded palletizing cell
  std::string mjcf;  // empty: the cell description's MJCF
  double control_dt = 0.02;
  double time_limit_min = 60;
  double max_wait_s = 15;
  bool terminate_on_halt = false;
  // kinematic mode: skip the SSM distance and the robot's forward kinematics on ticks where a
  // bound proves the robot stays in the free zone (results are bit-identical either way)
  bool skip_free_ticks = true;
};

struct ProcessConfig {
  int box_capacity = 6;
  int crate_capacity = 4;
  int feeder_capacity = 12;
  int feeder_initial = 12;
  int order_crates_a = 2;
  int order_crates_b = 2;
  // the payloads' masses, kg, simulated in dynamic mode (0: massless, as the MJCF's payload
  // geoms are)
  double piece_mass = 0;
  double box_mass = 0;
  double crate_mass = 0;
  // the cell description's own parameters set by cell.NAME (checked when the cell loads)
  std::map<std::string, double> cell_parameters;
};

// Where the human's motion comes from.
enum class HumanSource { kFsm, kTrace };

// human.source and human.trace: the FSM, or a recorded trajectory replayed (docs/perception.md,
// "Recorded humans"). Not part of the randomizable operator conditions.
struct HumanSourceConfig {
  HumanSource source = HumanSource::kFsm;
  std::string trace;  // CSV with columns t, x, y and optionally task
};

struct RobotConfig {
  double rail_vmax = 1.0;
  double rail_amax = 1.5;
  double joint_vmax = 1.6;
  double joint_amax = 3.0;
  double approach_height = 0.18;
  double grasp_s = 0.4;
  double release_s = 0.3;
  double tool_lock_s = 1.0;
};

struct HumanConfig {
  Range walk_speed{1.0, 1.4};
  Range pick_s{3, 6};
  Range load_s{6, 12};
  Range close_lid_s{4, 8};
  Range place_box_s{2, 4};
  Range desk_s{15, 45};
  Range weight_restock{1, 2};
  Range weight_close_lid{2, 4};
  Range weight_bring_box{2, 4};
  Range weight_desk{0.5, 1.5};
  int low_feeder_level = 4;
  double low_feeder_boost = 3.0;
  bool operator==(const HumanConfig&) const = default;
};

// the field lists of the states' encoding (byte_io.h)
template <typename V>
void Fields(V& v, HumanConfig& s) {
  v(s.walk_speed, s.pick_s, s.load_s, s.close_lid_s, s.place_box_s, s.desk_s, s.weight_restock,
    s.weight_close_lid, s.weight_bring_box, s.weight_desk, s.low_feeder_level, s.low_feeder_boost);
}

struct SsmConfig {
  SsmModel model = SsmModel::kIso15066;
  double v_human = 1.6;
  double v_robot = 0.5;
  double t_reaction = 0.1;
  double t_stop = 0.25;
  double c_intrusion = 0.1;
  double z_human = 0.05;
  double z_robot = 0.02;
  double slow_margin = 0.35;
  double zone_slow_override = 0.3;
  double ramp_up = 2.0;
  bool operator==(const SsmConfig&) const = default;
};

template <typename V>
void Fields(V& v, SsmConfig& s) {
  v(s.model, s.v_human, s.v_robot, s.t_reaction, s.t_stop, s.c_intrusion, s.z_human, s.z_robot,
    s.slow_margin, s.zone_slow_override, s.ramp_up);
}

// ssm.stopping_table: the stopping table iso15066_speed reads (hrc_commission --csv; empty: the
// ramp's own stop). Not part of the randomizable SSM conditions.
struct SsmStoppingConfig {
  std::string table;
};

struct RewardConfig {
  double w_time = -0.01;
  double piece = 0.05;
  double box = 0.2;
  double crate = 0.5;
  double order = 5.0;
  double lambda = 0.03;
  double halt_penalty = 50.0;
  double terminal_penalty = 0.0;
  double redundant_tool_change = 0.2;
  double needless_wait = 0.05;
};

// Masked PPO hyperparameters; defaults are sb3-contrib MaskablePPO's unless noted.
// The activation of the networks' hidden layers (learner.activation).
enum class Activation { kTanh, kRelu };

// What the critic reads (learner.critic_input): the policy's observation, or that observation
// followed by the oracle layout's fields (an asymmetric actor-critic: the critic sees the human
// FSM's internals in training, the actor only what perception.mode gives; only the actor is
// deployed).
enum class CriticInput { kObservation, kOracle };

struct LearnerConfig {
  int n_steps = 2048;  // rollout steps per environment per update
  int batch_size = 64;
  int n_epochs = 10;
  double learning_rate = 1e-4;  // MaskablePPO: 3e-4 (here PPO fine-tunes an imitated policy)
  bool anneal_lr = true;        // linear decay to 0 over total_steps (MaskablePPO: false)
  double gamma = 0.99;
  double gae_lambda = 0.95;
  double clip_range = 0.2;
  double clip_range_vf = 0;  // 0: no value clipping
  double ent_coef = 0.0;
  double vf_coef = 0.5;
  double max_grad_norm = 0.5;
  double target_kl = 0;  // 0: no early stop
  bool normalize_advantage = true;
  // the actor and the critic: `depth` hidden layers of `hidden` units each, then their output
  int hidden = 64;
  int depth = 2;
  Activation activation = Activation::kTanh;
  CriticInput critic_input = CriticInput::kObservation;
  long total_steps = 3000000;
  int checkpoint_every = 5;  // updates between checkpoints
  // imitation before PPO (DAgger): round 0 the teacher acts, later rounds the student's most
  // likely action does; the teacher labels every visited state; the actor is fitted to the
  // labels (cross-entropy) and the critic to the returns, over all rounds' data
  int imitation_rounds = 8;   // 0: none
  int imitation_steps = 256;  // steps per environment per round
  int imitation_epochs = 10;  // passes over all labelled data per round
  double imitation_lr = 1e-3;
  std::string imitation_teacher = "rollout";  // a policy name or checkpoint, as --policy
  // tracked mode, a curriculum from oracle to tracked fields: over the imitation and the first
  // `intent_curriculum_steps` PPO steps, the share of episodes whose perceived human fields hold
  // the truth (the human FSM's position, target, next zone and times) falls linearly from 1 to 0
  long intent_curriculum_steps = 0;  // 0: none
};

// What hrc_train evaluates at the end of a run.
struct EvalConfig {
  int episodes = 20;
  long seed = 1000000;  // seeds never used in training (training uses seed + env + N * episode)
  bool sample_actions = false;  // trained policies: false acts with the most likely action
};

// Which human future the branches of a planner's decision see.
enum class RolloutFuture {
  kSampled,  // `rollout`: forks whose human draws from the planner's own RNG (deployable)
  kExact,    // `clairvoyant`: exact copies of the episode (not deployable: an upper bound; one
             // copy suffices, more give the same scores)
  kBelief,   // `belief`: forks whose human's hidden intent (task, route, work time left) is drawn
             // from the goal filter's state (perception.mode=tracked): what a tracker can know
  kUntimed,  // `tree-untimed`: sampled forks whose human's work times in its current task are
             // redrawn from their human.* ranges given the time already worked: the present
             // state without the remaining work time, what a perfect position tracker could know
};

// The rollout planner (policies `rollout`, `clairvoyant` and `belief`): at each decision every
// valid action is simulated forward on `copies` forks of the twin, continued by the `base` policy
// for `horizon_s` simulated seconds and scored with the environment's reward. Branches run on the
// kinematic twin whatever the evaluated episode's physics.
struct PlannerConfig {
  int copies = 16;        // K: sampled human futures per action (clairvoyant: exact copies)
  double horizon_s = 30;  // H: simulated seconds each branch runs past the decision
  // W: seconds from the decision a branch runs under SSM (its first action always does);
  // later the robot ignores the human
  double safety_window_s = 0;
  // also keep SSM on until the branch's first productive motion has run: a Wait or tool change
  // is charged for the motion it leads to (never stalls under a strict SSM; more halts)
  bool charge_next_motion = false;
  // the value of a branch's end state where the base has none (a baseline): the reward the
  // remaining work would earn minus its nominal robot time, s per piece, box (its move to the
  // crate and the tool changes it implies) and crate; 0 everywhere: no value
  double work_piece_s = 7.25;
  double work_box_s = 20.7;
  double work_crate_s = 15.2;
  // the tree search (`tree`, `tree-clairvoyant`): branches search tree_depth decisions (each
  // under SSM), extending at each level the tree_width best sequences by every valid action
  int tree_depth = 2;
  int tree_width = 3;
  bool tree_extend_all = false;  // false: extend only sequences without a productive motion yet
  std::string base = "greedy";   // the policy that continues each branch: a baseline or checkpoint
  int threads = 1;               // threads for the branches of one decision (0: all cores)
};

// Data-parallel training (hrc_train started by torchrun, or with RANK, WORLD_SIZE, MASTER_ADDR
// and MASTER_PORT set): the process group's timeouts and checks.
struct DistributedConfig {
  double timeout_s = 60;  // the rendezvous and every collective; a silent rank ends the run
  int check_every = 10;   // PPO updates between checks that every rank holds equal parameters
};

// The most tracker measurements in flight at once (perception.latency_s x perception.rate_hz).
inline constexpr int kMaxMeasurementsInFlight = 60;

// The heaviest payload the arm carries, kg (process.*_mass, a stopping table's mass_kg): the
// rated payload of the UR10e-class arm of the cell model.
inline constexpr double kMaxPayloadKg = 12.5;

// What the policy sees of the human (the SSM always uses the true human volume): the human
// FSM's internals (oracle), a tracker and goal inference (tracked), or the published reference's
// observation, the true position, velocity and target zone without the task (seed).
enum class PerceptionMode { kOracle, kTracked, kSeed };

// How the goal filter expects a working human to leave its zone: the nominal mean work time
// there minus the time already spent (mean), or the expectation given the time already spent
// under the nominal work-time ranges, counting further tasks at the same zone (conditional), or
// that expectation learned from the operator's own stays at the zone seen this episode, pooled
// with the nominal model (adaptive, weighted by intent_adapt_weight).
enum class LeaveModel { kMean, kConditional, kAdaptive };

// The human tracker and the goal-inference filter of `tracked` mode (docs/DESIGN.md#perception).
struct PerceptionConfig {
  // oracle: the observation reads the human FSM (destination, task, time left); tracked: only
  // the tracker's measurements and the goal-inference filter's estimates; seed: the thesis's
  // observation (the FSM's position, velocity and destination; no task, no time left)
  PerceptionMode mode = PerceptionMode::kOracle;
  double noise_std = 0.05;      // m, Gaussian noise per position coordinate
  double latency_s = 0.1;       // s from the human being somewhere to the measurement arriving
  double rate_hz = 10;          // measurements per second (at most one per control tick)
  double dropout_prob = 0.01;   // probability that a measurement starts a dropout
  double dropout_mean_s = 0.5;  // s, mean length of a dropout (exponential)
  // goal inference: a walking human heads for its goal with von Mises heading noise
  double intent_kappa = 4;             // heading concentration (0: heading says nothing)
  double intent_stop_speed = 0.3;      // m/s below which the human counts as standing
  double intent_zone_radius = 0.3;     // m: standing this close to a zone's point is working there
  double intent_switch_rate = 0.02;    // 1/s: hazard that the goal changes while walking
  double intent_speed_window_s = 0.5;  // s of measurements the velocity estimate spans
  LeaveModel intent_leave_model = LeaveModel::kMean;  // the expected time to leaving
  // adaptive leave model: the nominal model counts as this many of the operator's stays
  double intent_adapt_weight = 2;
  // hrc_serve: the fastest a human may seem to move between two streamed measurements (plus
  // their noise); a faster pair is refused as a bad tick
  double max_speed = 5;  // m/s
};

// What hrc_render draws and how fast the video runs.
struct RenderConfig {
  int width = 640;   // pixels, even
  int height = 480;  // pixels, even
  std::string camera = "overview";
  double fps = 30;           // video frames per second
  double speed = 1;          // simulated seconds per video second
  double max_seconds = 0;    // simulated seconds rendered (0: the whole episode)
  double timeline_dt = 0.1;  // simulated seconds between timeline samples
};

// One key of the `randomize:` section: the range a numeric human.* or ssm.* key is drawn from
// at every episode's reset (randomize.KEY.min and randomize.KEY.max, both required).
struct RandomizedKey {
  Range range;
  bool has_min = false, has_max = false;
};

// The whole configuration. Defaults equal configs/default.yaml.
struct Config {
  EnvConfig env;
  ProcessConfig process;
  RobotConfig robot;
  HumanConfig human;
  HumanSourceConfig human_source;
  SsmStoppingConfig ssm_stopping;
  SsmConfig ssm;
  RewardConfig reward;
  LearnerConfig learner;
  EvalConfig eval;
  PlannerConfig planner;
  RenderConfig render;
  PerceptionConfig perception;
  DistributedConfig distributed;
  std::map<std::string, RandomizedKey> randomize;  // by key, e.g. "ssm.v_human"; empty: none
};

// One documented key of the configuration schema.
struct ConfigKeyInfo {
  std::string key;    // dotted path, e.g. "ssm.v_human"
  std::string range;  // accepted values, e.g. "[0.1, 5]" or "dynamic | kinematic"
  std::string value;  // current value as text
};

// Returns the embedded default configuration text (configs/default.yaml at build time).
const char* DefaultConfigYaml();

// Parses YAML text into `config`, starting from its current values. `source` names the input in
// error messages. Throws ConfigError for malformed YAML, unknown keys, wrong types or
// out-of-range values.
void ApplyYaml(const std::string& text, const std::string& source, Config* config);

// Loads a YAML file on top of `config`. Throws ConfigError if the file cannot be read or is bad.
void ApplyYamlFile(const std::string& path, Config* config);

// Applies one "key.path=value" override. Throws ConfigError on a bad key or value.
void ApplyOverride(const std::string& assignment, Config* config);

// Sets `key` to `value` (text as in YAML); `source` names the input in error messages (e.g. an
// app's own option). Throws ConfigError on a bad key or value.
void SetConfigKey(const std::string& source, const std::string& key, const std::string& value,
                  Config* config);

// Checks cross-key constraints (e.g. range min <= max). Throws ConfigError.
void Validate(const Config& config);

// Builds a configuration: the embedded defaults, then `file` (if not empty), then `overrides`,
// then validation. Throws ConfigError.
Config LoadConfig(const std::string& file, const std::vector<std::string>& overrides);

// Lists every key with its accepted range and current value, in schema order.
std::vector<ConfigKeyInfo> DescribeConfig(const Config& config);

// Returns `config` with every key of its randomize section drawn for the episode of `seed`, from
// a stream of its own (the human's stream is unchanged by randomization); integer keys draw
// among the integers of their range. Without a randomize section, returns `config`.
Config DrawRandomized(const Config& config, uint64_t seed);

// Sets `value` to the current value of numeric key `key` (e.g. "process.box_capacity",
// "human.pick_s.min"); returns false if there is no numeric key by that name.
bool ConfigNumber(const Config& config, const std::string& key, double* value);

// Serializes the configuration as YAML (all keys), e.g. for a run folder.
std::string ToYaml(const Config& config);

const char* PhysicsName(Physics physics);
// Returns the name of `mode` as perception.mode spells it ("oracle", "tracked", "seed").
const char* PerceptionModeName(PerceptionMode mode);
// Returns the name of `leave` as perception.intent_leave_model spells it ("mean",
// "conditional", "adaptive").
const char* LeaveModelName(LeaveModel leave);

// Returns the name of `a` as learner.activation spells it ("tanh", "relu").
const char* ActivationName(Activation a);

// Sets `out` to the activation named `name`; returns false if there is none by that name.
bool ActivationFromName(const std::string& name, Activation* out);

// Returns the name of `c` as learner.critic_input spells it ("observation", "oracle").
const char* CriticInputName(CriticInput c);

// Sets `out` to the critic input named `name`; returns false if there is none by that name.
bool CriticInputFromName(const std::string& name, CriticInput* out);

}  // namespace hrc

#endif  // HRC_BASE_CONFIG_H_
