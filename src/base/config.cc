#include "hrc/base/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "default_config_yaml.h"
#include "hrc/base/file_io.h"
#include "hrc/base/rng.h"
#include "hrc/base/text.h"

namespace hrc {
namespace {

// the names of learner.activation
constexpr std::array<std::pair<const char*, Activation>, 2> kActivationNames = {
    {{"tanh", Activation::kTanh}, {"relu", Activation::kRelu}}};
// the names of learner.critic_input
constexpr std::array<std::pair<const char*, CriticInput>, 2> kCriticInputNames = {
    {{"observation", CriticInput::kObservation}, {"oracle", CriticInput::kOracle}}};
// the names of perception.mode
constexpr std::array<std::pair<const char*, PerceptionMode>, 3> kPerceptionModeNames = {
    {{"oracle", PerceptionMode::kOracle},
     {"tracked", PerceptionMode::kTracked},
     {"seed", PerceptionMode::kSeed}}};
// the names of perception.intent_leave_model
constexpr std::array<std::pair<const char*, LeaveModel>, 3> kLeaveModelNames = {
    {{"mean", LeaveModel::kMean},
     {"conditional", LeaveModel::kConditional},
     {"adaptive", LeaveModel::kAdaptive}}};

// the name of `value` in `names` ("?" if it has none)
template <typename E, size_t N>
const char* NameOf(const std::array<std::pair<const char*, E>, N>& names, E value) {
  for (const auto& [name, v] : names) {
    if (v == value) return name;
  }
  return "?";
}

// sets `out` to the value named `name` in `names`; false if there is none
template <typename E, size_t N>
bool ValueOf(const std::array<std::pair<const char*, E>, N>& names, const std::string& name,
             E* out) {
  for (const auto& [n, v] : names) {
    if (name == n) {
      *out = v;
      return true;
    }
  }
  return false;
}

// one schema entry: a leaf key bound to a field of Config
struct Param {
  std::string key;
  std::string range;
  // parses `text` into the field; returns false if the value is not accepted
  std::function<bool(Config*, const std::string&)> set;
  std::function<std::string(const Config&)> get;
  enum Kind { kOther, kReal, kInteger } kind = kOther;  // numeric keys may be randomized
  // numeric keys: the unit and what the bounds stand for (physics, or what the model can
  // represent), named after the range in --list-keys and in every refusal
  std::string note;
  // numeric keys: the exact value (get() prints it for people)
  std::function<double(const Config&)> number;
};

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// `text` as an error line echoes it: escaped (a NUL byte or a newline would cut the line) and
// at most 200 bytes, keeping its start and its end, so the rule after it is never lost
std::string Echo(const std::string& text) { return PrintableLine(text, 200); }

bool ParseDouble(const std::string& text, double* out) {
  try {
    size_t used = 0;
    double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) return false;
    *out = v;
    return true;
  } catch (...) {
    return false;
  }
}

bool ParseInt(const std::string& text, int* out) {
  try {
    size_t used = 0;
    long v = std::stol(text, &used);
    if (used != text.size()) return false;
    *out = static_cast<int>(v);
    return v == *out;
  } catch (...) {
    return false;
  }
}

template <typename Member>
Param Real(const std::string& key, Member member, double lo, double hi, const std::string& note) {
  return {key,
          "a number in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "]",
          [=](Config* c, const std::string& t) {
            double v;
            if (!ParseDouble(t, &v) || v < lo || v > hi) return false;
            member(*c) = v;
            return true;
          },
          [=](const Config& c) { return FormatNumber(member(const_cast<Config&>(c))); },
          Param::kReal,
          note,
          [=](const Config& c) { return static_cast<double>(member(const_cast<Config&>(c))); }};
}

template <typename Member>
Param EvenInt(const std::string& key, Member member, int lo, int hi, const std::string& note) {
  return {key,
          "an even integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
          [=](Config* c, const std::string& t) {
            int v;
            if (!ParseInt(t, &v) || v < lo || v > hi || v % 2 != 0) return false;
            member(*c) = v;
            return true;
          },
          [=](const Config& c) { return std::to_string(member(const_cast<Config&>(c))); },
          Param::kOther,
          note};
}

template <typename Member>
Param Int(const std::string& key, Member member, int lo, int hi, const std::string& note) {
  return {key,
          "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
          [=](Config* c, const std::string& t) {
            int v;
            if (!ParseInt(t, &v) || v < lo || v > hi) return false;
            member(*c) = v;
            return true;
          },
          [=](const Config& c) { return std::to_string(member(const_cast<Config&>(c))); },
          Param::kInteger,
          note,
          [=](const Config& c) { return static_cast<double>(member(const_cast<Config&>(c))); }};
}

template <typename Member>
Param Long(const std::string& key, Member member, long long lo, long long hi,
           const std::string& note) {
  return {key,
          "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
          [=](Config* c, const std::string& t) {
            try {
              size_t used = 0;
              long long v = std::stoll(t, &used);
              if (used != t.size() || v < lo || v > hi) return false;
              member(*c) = v;
              return true;
            } catch (...) {
              return false;
            }
          },
          [=](const Config& c) { return std::to_string(member(const_cast<Config&>(c))); },
          Param::kOther,
          note};
}

// a key naming a file or a policy: any text but one holding a NUL byte, which would end the
// name early where the system reads it (another file would be opened)
template <typename Member>
Param Text(const std::string& key, Member member, const std::string& range, bool allow_empty) {
  return {key, range,
          [=](Config* c, const std::string& t) {
            if ((!allow_empty && t.empty()) || t.find('\0') != std::string::npos) return false;
            member(*c) = t;
            return true;
          },
          [=](const Config& c) { return member(const_cast<Config&>(c)); }};
}

template <typename Member>
Param Bool(const std::string& key, Member member) {
  return {key, "true | false",
          [=](Config* c, const std::string& t) {
            if (t == "true") {
              member(*c) = true;
            } else if (t == "false") {
              member(*c) = false;
            } else {
              return false;
            }
            return true;
          },
          [=](const Config& c) {
            return std::string(member(const_cast<Config&>(c)) ? "true" : "false");
          }};
}

template <typename E, typename Member>
Param Enum(const std::string& key, Member member, std::vector<std::pair<std::string, E>> names) {
  std::string range;
  for (const auto& [n, e] : names) range += (range.empty() ? "" : " | ") + n;
  return {key, range,
          [=](Config* c, const std::string& t) {
            for (const auto& [n, e] : names) {
              if (n == t) {
                member(*c) = e;
                return true;
              }
            }
            return false;
          },
          [=](const Config& c) {
            for (const auto& [n, e] : names) {
              if (member(const_cast<Config&>(c)) == e) return n;
            }
            return std::string("?");
          }};
}

// two leaves key.min and key.max for a Range
template <typename Member>
void AddRange(std::vector<Param>* out, const std::string& key, Member member, double lo, double hi,
              const std::string& note) {
  out->push_back(Real(
      key + ".min", [=](Config& c) -> double& { return member(c).min; }, lo, hi, note));
  out->push_back(Real(
      key + ".max", [=](Config& c) -> double& { return member(c).max; }, lo, hi, note));
}

#define HRC_FIELD(path) \
  [](Config & c) -> auto& { return c.path; }

// the schema, one function per section of Config (in the order of config.h): every key a
// user may set, its type, its accepted range and what the range's ends stand for
void AddEnvKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(Enum<Physics>("env.physics", HRC_FIELD(env.physics),
                            {{"dynamic", Physics::kDynamic}, {"kinematic", Physics::kKinematic}}));
  p.push_back(Text("env.cell", HRC_FIELD(env.cell),
                   "a path to a cell description (docs/cells.md), or empty for the embedded "
                   "palletizing cell",
                   true));
  p.push_back(Text("env.mjcf", HRC_FIELD(env.mjcf),
                   "a path to an MJCF file, or empty for the cell description's", true));
  p.push_back(Real("env.control_dt", HRC_FIELD(env.control_dt), 0.004, 0.1,
                   "s; from a 250 Hz servo tick to a 10 Hz safety-sensor tick, past which the "
                   "SSM reacts too late"));
  p.push_back(Real("env.time_limit_min", HRC_FIELD(env.time_limit_min), 1, 600,
                   "simulated min; at most a 10-hour shift"));
  p.push_back(Real("env.max_wait_s", HRC_FIELD(env.max_wait_s), 0.5, 300,
                   "s; at most 5 min idle in one Wait"));
  p.push_back(Bool("env.terminate_on_halt", HRC_FIELD(env.terminate_on_halt)));
  p.push_back(Bool("env.skip_free_ticks", HRC_FIELD(env.skip_free_ticks)));
}

void AddProcessKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(Int("process.box_capacity", HRC_FIELD(process.box_capacity), 1, 6,
                  "pieces; at most the 6 places of a box"));
  p.push_back(Int("process.crate_capacity", HRC_FIELD(process.crate_capacity), 1, 4,
                  "boxes; at most the 4 places of a crate"));
  p.push_back(Int("process.feeder_capacity", HRC_FIELD(process.feeder_capacity), 1, 12,
                  "pieces; at most the 12 slots of a feeder in the cell model"));
  p.push_back(Int("process.feeder_initial", HRC_FIELD(process.feeder_initial), 0, 12,
                  "pieces; at most process.feeder_capacity"));
  p.push_back(Int("process.order_crates_a", HRC_FIELD(process.order_crates_a), 0, 20,
                  "crates; at most 20 per type, 40 crates are about 4 simulated hours of work"));
  p.push_back(Int("process.order_crates_b", HRC_FIELD(process.order_crates_b), 0, 20,
                  "crates; at most 20 per type, 40 crates are about 4 simulated hours of work"));
  // what the arm carries: at most its rated payload
  const std::string payload_note =
      "kg; at most " + FormatNumber(kMaxPayloadKg) + ", the UR10e-class arm's rated payload";
  p.push_back(
      Real("process.piece_mass", HRC_FIELD(process.piece_mass), 0, kMaxPayloadKg, payload_note));
  p.push_back(
      Real("process.box_mass", HRC_FIELD(process.box_mass), 0, kMaxPayloadKg, payload_note));
  p.push_back(
      Real("process.crate_mass", HRC_FIELD(process.crate_mass), 0, kMaxPayloadKg, payload_note));
}

void AddRobotKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(Real("robot.rail_vmax", HRC_FIELD(robot.rail_vmax), 0.05, 3,
                   "m/s; at most 3, a fast linear axis"));
  p.push_back(Real("robot.rail_amax", HRC_FIELD(robot.rail_amax), 0.05, 10, "m/s^2; at most 1 g"));
  p.push_back(Real("robot.joint_vmax", HRC_FIELD(robot.joint_vmax), 0.05, 3.2,
                   "rad/s; at most the UR10e-class joints' 180 deg/s"));
  p.push_back(Real("robot.joint_amax", HRC_FIELD(robot.joint_amax), 0.05, 20,
                   "rad/s^2; at most 20, beyond what the arm's servos track"));
  p.push_back(Real("robot.approach_height", HRC_FIELD(robot.approach_height), 0.05, 0.4,
                   "m above a pick or place point; at most 0.4, the arm's clearance over the "
                   "bench"));
  p.push_back(
      Real("robot.grasp_s", HRC_FIELD(robot.grasp_s), 0, 10, "s; a gripper closes within 10 s"));
  p.push_back(
      Real("robot.release_s", HRC_FIELD(robot.release_s), 0, 10, "s; a gripper opens within 10 s"));
  p.push_back(Real("robot.tool_lock_s", HRC_FIELD(robot.tool_lock_s), 0, 10,
                   "s; a tool changer locks within 10 s"));
}

void AddHumanKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  const std::string task = "s; a task of at most 10 min";
  const std::string weight = "a task weight, only ratios matter; at most 100";
  AddRange(&p, "human.walk_speed", HRC_FIELD(human.walk_speed), 0.1, 3,
           "m/s; at most 3, faster is running");
  AddRange(&p, "human.pick_s", HRC_FIELD(human.pick_s), 0, 600, task);
  AddRange(&p, "human.load_s", HRC_FIELD(human.load_s), 0, 600, task);
  AddRange(&p, "human.close_lid_s", HRC_FIELD(human.close_lid_s), 0, 600, task);
  AddRange(&p, "human.place_box_s", HRC_FIELD(human.place_box_s), 0, 600, task);
  AddRange(&p, "human.desk_s", HRC_FIELD(human.desk_s), 0.1, 3600,
           "s; at most an hour at the desk");
  AddRange(&p, "human.weight_restock", HRC_FIELD(human.weight_restock), 0, 100, weight);
  AddRange(&p, "human.weight_close_lid", HRC_FIELD(human.weight_close_lid), 0, 100, weight);
  AddRange(&p, "human.weight_bring_box", HRC_FIELD(human.weight_bring_box), 0, 100, weight);
  AddRange(&p, "human.weight_desk", HRC_FIELD(human.weight_desk), 0.001, 100,
           weight + ", and above 0: desk work always has weight");
  p.push_back(Enum<HumanSource>("human.source", HRC_FIELD(human_source.source),
                                {{"fsm", HumanSource::kFsm}, {"trace", HumanSource::kTrace}}));
  p.push_back(Text("human.trace", HRC_FIELD(human_source.trace),
                   "a CSV file of the human's trajectory (columns t, x, y and optionally task), "
                   "or empty",
                   true));
  p.push_back(Int("human.low_feeder_level", HRC_FIELD(human.low_feeder_level), 0, 12,
                  "pieces; at most the 12 slots of a feeder"));
  p.push_back(Real("human.low_feeder_boost", HRC_FIELD(human.low_feeder_boost), 1, 100,
                   "a weight multiplier; at most 100"));
}

void AddSsmKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(Enum<SsmModel>("ssm.model", HRC_FIELD(ssm.model),
                             {{"iso15066", SsmModel::kIso15066},
                              {"zones", SsmModel::kZones},
                              {"iso15066_speed", SsmModel::kIso15066Speed}}));
  p.push_back(Real("ssm.v_human", HRC_FIELD(ssm.v_human), 0, 5,
                   "m/s; ISO 13855 assumes 1.6 to 2, and 5 is a human running"));
  p.push_back(Real("ssm.v_robot", HRC_FIELD(ssm.v_robot), 0, 5,
                   "m/s; at most 5, far beyond the robot speeds of a collaborative cell"));
  p.push_back(Real("ssm.t_reaction", HRC_FIELD(ssm.t_reaction), 0, 2,
                   "s; T_r, at most 2: safety sensors and controllers react in well under 1 s"));
  p.push_back(Real("ssm.t_stop", HRC_FIELD(ssm.t_stop), 0.02, 2,
                   "s; T_s, from one 50 Hz tick to a 2 s stop ramp"));
  p.push_back(Real("ssm.c_intrusion", HRC_FIELD(ssm.c_intrusion), 0, 1.5,
                   "m; C, at most 1.5, beyond ISO 13855's 1.2 m of a body reaching in"));
  p.push_back(Real("ssm.z_human", HRC_FIELD(ssm.z_human), 0, 0.5,
                   "m; Z_d, at most 0.5, a tracker that could not tell two people apart"));
  p.push_back(Real("ssm.z_robot", HRC_FIELD(ssm.z_robot), 0, 0.5,
                   "m; Z_r, at most 0.5 of uncertainty in the robot's position"));
  p.push_back(Real("ssm.slow_margin", HRC_FIELD(ssm.slow_margin), 0.01, 3,
                   "m; at most 3, about the cell's depth"));
  p.push_back(Real("ssm.zone_slow_override", HRC_FIELD(ssm.zone_slow_override), 0.05, 1,
                   "a share of full speed; at most 1"));
  p.push_back(Real("ssm.ramp_up", HRC_FIELD(ssm.ramp_up), 0.1, 100,
                   "1/s; at most 100, full speed within 10 ms"));
  p.push_back(Text("ssm.stopping_table", HRC_FIELD(ssm_stopping.table),
                   "a path to a stopping table CSV (hrc_commission --csv), or empty for the "
                   "ramp's stop",
                   true));
}

void AddRewardKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  // rewards only rescale above these (PPO normalizes advantages; the value head learns returns)
  const std::string per_unit = "reward per unit of work; at most 100";
  const std::string penalty = "reward; at most 1000";
  p.push_back(Real("reward.w_time", HRC_FIELD(reward.w_time), -10, 0,
                   "reward per simulated s; a penalty of at most 10 per s"));
  p.push_back(Real("reward.piece", HRC_FIELD(reward.piece), 0, 100, per_unit));
  p.push_back(Real("reward.box", HRC_FIELD(reward.box), 0, 100, per_unit));
  p.push_back(Real("reward.crate", HRC_FIELD(reward.crate), 0, 100, per_unit));
  p.push_back(Real("reward.order", HRC_FIELD(reward.order), 0, 1000, penalty));
  p.push_back(Real("reward.lambda", HRC_FIELD(reward.lambda), 0, 1000,
                   "reward per s in the slowing zone; at most 1000"));
  p.push_back(Real("reward.halt_penalty", HRC_FIELD(reward.halt_penalty), 0, 1000,
                   "reward per halt, times reward.lambda; at most 1000"));
  p.push_back(
      Real("reward.terminal_penalty", HRC_FIELD(reward.terminal_penalty), 0, 1000, penalty));
  p.push_back(Real("reward.redundant_tool_change", HRC_FIELD(reward.redundant_tool_change), 0, 100,
                   per_unit));
  p.push_back(Real("reward.needless_wait", HRC_FIELD(reward.needless_wait), 0, 100, per_unit));
}

void AddLearnerKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  const std::string steps = "steps per environment; at most 2^20, a rollout buffer of GBs";
  const std::string rate = "Adam step size; at most 1, beyond which training diverges";
  const std::string share = "a factor of at most 1";
  const std::string weight = "a loss weight";
  p.push_back(Int("learner.n_steps", HRC_FIELD(learner.n_steps), 8, 1 << 20, steps));
  p.push_back(Int("learner.batch_size", HRC_FIELD(learner.batch_size), 2, 1 << 20,
                  "samples; at most 2^20, a rollout's worth"));
  p.push_back(Int("learner.n_epochs", HRC_FIELD(learner.n_epochs), 1, 100,
                  "passes per update; at most 100"));
  p.push_back(Real("learner.learning_rate", HRC_FIELD(learner.learning_rate), 1e-7, 1, rate));
  p.push_back(Bool("learner.anneal_lr", HRC_FIELD(learner.anneal_lr)));
  p.push_back(Real("learner.gamma", HRC_FIELD(learner.gamma), 0, 1, "a discount; " + share));
  p.push_back(
      Real("learner.gae_lambda", HRC_FIELD(learner.gae_lambda), 0, 1, "GAE's lambda; " + share));
  p.push_back(Real("learner.clip_range", HRC_FIELD(learner.clip_range), 0.001, 10,
                   "of the probability ratio; at most 10, no clipping in effect"));
  p.push_back(Real("learner.clip_range_vf", HRC_FIELD(learner.clip_range_vf), 0, 1000,
                   "reward units, 0: no value clipping; at most 1000"));
  p.push_back(
      Real("learner.ent_coef", HRC_FIELD(learner.ent_coef), 0, 10, weight + "; at most 10"));
  p.push_back(
      Real("learner.vf_coef", HRC_FIELD(learner.vf_coef), 0, 100, weight + "; at most 100"));
  p.push_back(Real("learner.max_grad_norm", HRC_FIELD(learner.max_grad_norm), 0.001, 1000,
                   "a gradient norm; at most 1000, no clipping in effect"));
  p.push_back(Real("learner.target_kl", HRC_FIELD(learner.target_kl), 0, 10,
                   "nats, 0: no early stop; at most 10"));
  p.push_back(Bool("learner.normalize_advantage", HRC_FIELD(learner.normalize_advantage)));
  p.push_back(Int("learner.hidden", HRC_FIELD(learner.hidden), 4, 4096,
                  "units per layer; at most 4096, beyond training on a CPU"));
  p.push_back(Int("learner.depth", HRC_FIELD(learner.depth), 1, 8, "hidden layers; at most 8"));
  p.push_back(Enum<Activation>("learner.activation", HRC_FIELD(learner.activation),
                               std::vector<std::pair<std::string, Activation>>(
                                   kActivationNames.begin(), kActivationNames.end())));
  p.push_back(Enum<CriticInput>("learner.critic_input", HRC_FIELD(learner.critic_input),
                                std::vector<std::pair<std::string, CriticInput>>(
                                    kCriticInputNames.begin(), kCriticInputNames.end())));
  p.push_back(Long("learner.total_steps", HRC_FIELD(learner.total_steps), 0, 10000000000LL,
                   "environment steps; at most 1e10, years on a CPU"));
  p.push_back(Int("learner.checkpoint_every", HRC_FIELD(learner.checkpoint_every), 1, 100000,
                  "updates; at most 100000"));
  p.push_back(Long("learner.intent_curriculum_steps", HRC_FIELD(learner.intent_curriculum_steps), 0,
                   10000000000LL, "environment steps, 0: none; at most 1e10, years on a CPU"));
  p.push_back(Int("learner.imitation_rounds", HRC_FIELD(learner.imitation_rounds), 0, 1000,
                  "rounds, 0: none; at most 1000"));
  p.push_back(
      Int("learner.imitation_steps", HRC_FIELD(learner.imitation_steps), 1, 1 << 20, steps));
  p.push_back(Int("learner.imitation_epochs", HRC_FIELD(learner.imitation_epochs), 1, 1000,
                  "passes per round; at most 1000"));
  p.push_back(Real("learner.imitation_lr", HRC_FIELD(learner.imitation_lr), 1e-7, 1, rate));
  p.push_back(Text("learner.imitation_teacher", HRC_FIELD(learner.imitation_teacher),
                   "a policy name (greedy, proactive-rule, rollout, clairvoyant, belief, ...) or "
                   "a checkpoint file or run folder",
                   false));
}

void AddEvalKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(
      Int("eval.episodes", HRC_FIELD(eval.episodes), 1, 100000, "episodes; at most 100000"));
  p.push_back(Long("eval.seed", HRC_FIELD(eval.seed), 0, 1LL << 62,
                   "a seed; at most 2^62, so that the episodes' seeds stay below 2^63"));
  p.push_back(Bool("eval.sample_actions", HRC_FIELD(eval.sample_actions)));
}

void AddPlannerKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  const std::string work = "robot s per unit of work; at most 10 min";
  p.push_back(
      Int("planner.copies", HRC_FIELD(planner.copies), 1, 256, "forks per action; at most 256"));
  p.push_back(Real("planner.horizon_s", HRC_FIELD(planner.horizon_s), 1, 3600,
                   "simulated s; at most an hour ahead"));
  p.push_back(Real("planner.safety_window_s", HRC_FIELD(planner.safety_window_s), 0, 3600,
                   "simulated s, planner.horizon_s or more: all; at most an hour"));
  p.push_back(Bool("planner.charge_next_motion", HRC_FIELD(planner.charge_next_motion)));
  p.push_back(Real("planner.work_piece_s", HRC_FIELD(planner.work_piece_s), 0, 600, work));
  p.push_back(Real("planner.work_box_s", HRC_FIELD(planner.work_box_s), 0, 600, work));
  p.push_back(Real("planner.work_crate_s", HRC_FIELD(planner.work_crate_s), 0, 600, work));
  p.push_back(Int("planner.tree_depth", HRC_FIELD(planner.tree_depth), 1, 4,
                  "decisions; at most 4, 9^4 sequences"));
  p.push_back(Int("planner.tree_width", HRC_FIELD(planner.tree_width), 1, 32,
                  "sequences; at most every action of a cell (a description has at most 32)"));
  p.push_back(Bool("planner.tree_extend_all", HRC_FIELD(planner.tree_extend_all)));
  // a name of the policy registry that acts alone (resolving a planner refuses a planner
  // here, naming this key), or a checkpoint file or run folder
  p.push_back(Text("planner.base", HRC_FIELD(planner.base),
                   "greedy | proactive-rule | random | a checkpoint file or run folder", false));
  p.push_back(Int("planner.threads", HRC_FIELD(planner.threads), 0, 1024,
                  "threads, 0: all cores; at most 1024"));
}

void AddDistributedKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(Real("distributed.timeout_s", HRC_FIELD(distributed.timeout_s), 1, 86400,
                   "s; at most a day"));
  p.push_back(Int("distributed.check_every", HRC_FIELD(distributed.check_every), 1, 1000000,
                  "PPO updates; at most 1000000"));
}

void AddPerceptionKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(Enum<PerceptionMode>("perception.mode", HRC_FIELD(perception.mode),
                                   std::vector<std::pair<std::string, PerceptionMode>>(
                                       kPerceptionModeNames.begin(), kPerceptionModeNames.end())));
  p.push_back(Real("perception.noise_std", HRC_FIELD(perception.noise_std), 0, 1,
                   "m; at most 1, a tracker that cannot tell the zones apart"));
  p.push_back(Real("perception.latency_s", HRC_FIELD(perception.latency_s), 0, 2,
                   "s; at most 2, and latency_s x rate_hz at most 60"));
  p.push_back(Real("perception.rate_hz", HRC_FIELD(perception.rate_hz), 0.5, 250,
                   "Hz; at most 1 / env.control_dt, 250 at the finest tick"));
  p.push_back(Real("perception.dropout_prob", HRC_FIELD(perception.dropout_prob), 0, 0.5,
                   "a probability per measurement; at most 0.5"));
  p.push_back(Real("perception.dropout_mean_s", HRC_FIELD(perception.dropout_mean_s), 0, 60,
                   "s; at most a minute"));
  p.push_back(Real("perception.intent_kappa", HRC_FIELD(perception.intent_kappa), 0, 100,
                   "a von Mises concentration; at most 100, headings within 6 deg"));
  p.push_back(Real("perception.intent_stop_speed", HRC_FIELD(perception.intent_stop_speed), 0.01, 2,
                   "m/s; at most 2, a walk"));
  p.push_back(Real("perception.intent_zone_radius", HRC_FIELD(perception.intent_zone_radius), 0.05,
                   2, "m; at most 2, beyond the zones' spacing"));
  p.push_back(Real("perception.intent_switch_rate", HRC_FIELD(perception.intent_switch_rate), 0, 10,
                   "1/s; at most 10"));
  p.push_back(Real("perception.intent_speed_window_s", HRC_FIELD(perception.intent_speed_window_s),
                   0.05, 5, "s; at most 5"));
  p.push_back(Enum<LeaveModel>("perception.intent_leave_model",
                               HRC_FIELD(perception.intent_leave_model),
                               std::vector<std::pair<std::string, LeaveModel>>(
                                   kLeaveModelNames.begin(), kLeaveModelNames.end())));
  p.push_back(Real("perception.intent_adapt_weight", HRC_FIELD(perception.intent_adapt_weight), 0,
                   1000, "stays the nominal model counts as; at most 1000"));
  p.push_back(Real("perception.max_speed", HRC_FIELD(perception.max_speed), 1, 100,
                   "m/s; at most 100, a human's speed plus the noise of two close measurements"));
}

void AddRenderKeys(std::vector<Param>* out) {
  std::vector<Param>& p = *out;
  p.push_back(EvenInt("render.width", HRC_FIELD(render.width), 16, 4096,
                      "pixels; at most 4096, H.264's 4K"));
  p.push_back(EvenInt("render.height", HRC_FIELD(render.height), 16, 4096,
                      "pixels; at most 4096, H.264's 4K"));
  p.push_back(Text("render.camera", HRC_FIELD(render.camera),
                   "a camera name of the cell model (overview, top, side)", false));
  p.push_back(Real("render.fps", HRC_FIELD(render.fps), 1, 120, "video frames per s; at most 120"));
  p.push_back(Real("render.speed", HRC_FIELD(render.speed), 0.1, 1000,
                   "simulated s per video s; at most 1000"));
  p.push_back(Real("render.max_seconds", HRC_FIELD(render.max_seconds), 0, 36000,
                   "simulated s, 0: the whole episode; at most 36000, the longest episode"));
  p.push_back(Real("render.timeline_dt", HRC_FIELD(render.timeline_dt), 0.02, 60,
                   "simulated s; at most a minute"));
}

// the schema: every key a user may set, section by section
const std::vector<Param>& Schema() {
  static const std::vector<Param> schema = [] {
    std::vector<Param> p;
    AddEnvKeys(&p);
    AddProcessKeys(&p);
    AddRobotKeys(&p);
    AddHumanKeys(&p);
    AddSsmKeys(&p);
    AddRewardKeys(&p);
    AddLearnerKeys(&p);
    AddEvalKeys(&p);
    AddPlannerKeys(&p);
    AddDistributedKeys(&p);
    AddPerceptionKeys(&p);
    AddRenderKeys(&p);
    return p;
  }();
  return schema;
}

#undef HRC_FIELD

// what follows a refused value: the unit and what the bounds stand for, and for a text key
// why a NUL byte is refused
std::string NoteOf(const Param& p, const std::string& value) {
  if (!p.note.empty()) return " (" + p.note + ")";
  if (value.find('\0') != std::string::npos) {
    return " (a NUL byte would end the name early: no file or policy name holds one)";
  }
  return "";
}

const Param* FindParam(const std::string& key) {
  for (const Param& p : Schema()) {
    if (p.key == key) return &p;
  }
  return nullptr;
}

constexpr char kRandomize[] = "randomize.";
constexpr char kRandomizeRange[] =
    "ranges for numeric human.* and ssm.* keys, drawn per episode: randomize.KEY.min and "
    "randomize.KEY.max (each accepted as KEY itself)";

// the key a randomize.* key draws, if it may be randomized
const Param* RandomizableParam(const std::string& key) {
  const Param* p = FindParam(key);
  if (!p || p->kind == Param::kOther) return nullptr;
  if (key.rfind("human.", 0) != 0 && key.rfind("ssm.", 0) != 0) return nullptr;
  return p;
}

// sets one end of a randomize.KEY range; the value must be one KEY itself accepts
void SetRandomizeKey(const std::string& source, const std::string& key, const std::string& value,
                     Config* config) {
  const size_t dot = key.rfind('.');
  const std::string end = dot == std::string::npos ? "" : key.substr(dot + 1);
  const std::string target = dot == std::string::npos
                                 ? ""
                                 : key.substr(sizeof(kRandomize) - 1, dot - sizeof(kRandomize) + 1);
  const Param* p = RandomizableParam(target);
  if ((end != "min" && end != "max") || !p) {
    throw ConfigError(source + ": unknown key '" + Echo(key) + "' (the randomize section takes " +
                      kRandomizeRange + ")");
  }
  Config scratch;
  if (!p->set(&scratch, value)) {
    throw ConfigError(source + ": key '" + key + "' expects " + p->range + " (as '" + target +
                      "'), got '" + Echo(value) + "'" + NoteOf(*p, value));
  }
  double v = 0;
  ParseDouble(value, &v);
  RandomizedKey& r = config->randomize[target];
  (end == "min" ? r.range.min : r.range.max) = v;
  (end == "min" ? r.has_min : r.has_max) = true;
}

// the cell description's own numbers (docs/cells.md#parameters): cell.NAME, checked against the
// description when the cell loads
constexpr char kCellSection[] = "cell.";

void SetKey(const std::string& source, const std::string& key, const std::string& value,
            Config* config) {
  if (key.rfind(kRandomize, 0) == 0) return SetRandomizeKey(source, key, value, config);
  if (key.rfind(kCellSection, 0) == 0 && key.size() > sizeof(kCellSection) - 1) {
    double v = 0;
    if (!ParseDouble(value, &v)) {
      throw ConfigError(source + ": key '" + Echo(key) + "' expects a number (a parameter of " +
                        "the cell description, env.cell), got '" + Echo(value) + "'");
    }
    config->process.cell_parameters[key.substr(sizeof(kCellSection) - 1)] = v;
    return;
  }
  const Param* p = FindParam(key);
  if (!p) throw ConfigError(source + ": unknown key '" + Echo(key) + "'");
  if (!p->set(config, value)) {
    throw ConfigError(source + ": key '" + key + "' expects " + p->range + ", got '" + Echo(value) +
                      "'" + NoteOf(*p, value));
  }
}

// flattens nested maps into dotted leaf keys
void Walk(const YAML::Node& node, const std::string& prefix, const std::string& source,
          Config* config) {
  if (node.IsMap()) {
    // yaml-cpp keeps repeated keys of a mapping: refuse them instead of letting one win
    std::map<std::string, int> seen;  // key -> line
    for (const auto& kv : node) {
      std::string name = kv.first.as<std::string>();
      std::string key = prefix.empty() ? name : prefix + "." + name;
      const int line = kv.first.Mark().line + 1;
      auto [at, fresh] = seen.emplace(name, line);
      if (!fresh) {
        throw ConfigError(source + ": line " + std::to_string(line) + ": duplicate key '" +
                          Echo(key) + "' (first given at line " + std::to_string(at->second) + ")");
      }
      Walk(kv.second, key, source, config);
    }
    return;
  }
  if (prefix.empty()) {
    if (node.IsNull()) return;  // an empty file changes nothing
    throw ConfigError(source + ": expected a mapping of sections at the top level");
  }
  if (!node.IsScalar() && !node.IsNull()) {
    if (prefix.rfind(kRandomize, 0) == 0) {
      throw ConfigError(source + ": key '" + Echo(prefix) + "' expects a number, got a " +
                        (node.IsSequence() ? "list" : "mapping") +
                        " (the randomize section takes " + kRandomizeRange + ")");
    }
    if (!FindParam(prefix)) throw ConfigError(source + ": unknown key '" + Echo(prefix) + "'");
    throw ConfigError(source + ": key '" + prefix + "' expects " + FindParam(prefix)->range +
                      ", got a " + (node.IsSequence() ? "list" : "mapping"));
  }
  SetKey(source, prefix, node.IsNull() ? "" : node.Scalar(), config);
}

}  // namespace

const char* DefaultConfigYaml() { return kDefaultConfigYaml; }

const char* PhysicsName(Physics physics) {
  return physics == Physics::kDynamic ? "dynamic" : "kinematic";
}

const char* ActivationName(Activation a) { return NameOf(kActivationNames, a); }

bool ActivationFromName(const std::string& name, Activation* out) {
  return ValueOf(kActivationNames, name, out);
}

const char* CriticInputName(CriticInput c) { return NameOf(kCriticInputNames, c); }

bool CriticInputFromName(const std::string& name, CriticInput* out) {
  return ValueOf(kCriticInputNames, name, out);
}

const char* PerceptionModeName(PerceptionMode mode) { return NameOf(kPerceptionModeNames, mode); }

const char* LeaveModelName(LeaveModel leave) { return NameOf(kLeaveModelNames, leave); }

void ApplyYaml(const std::string& text, const std::string& source, Config* config) {
  // YAML's character set has no control bytes but tab and line breaks; yaml-cpp reads a NUL or
  // another control byte as something else (an escape, a hex number), so name it here
  for (size_t at = 0; at < text.size(); ++at) {
    const unsigned char c = static_cast<unsigned char>(text[at]);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) {
      const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
      throw ConfigError(source + ": line " + std::to_string(line) + ": control byte " +
                        PrintableLine(text.substr(at, 1)) +
                        " (a config is YAML text: no control bytes but tabs and line breaks)");
    }
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": malformed YAML at line " + std::to_string(e.mark.line + 1) +
                      ": " + Echo(e.msg));
  }
  Walk(root, "", source, config);
}

void ApplyYamlFile(const std::string& path, Config* config) {
  std::string text;
  try {
    text = ReadFile(path, "config file");
  } catch (const IoError& e) {
    throw ConfigError(e.what());  // a config that cannot be read is bad input
  }
  ApplyYaml(text, path, config);
}

void ApplyOverride(const std::string& assignment, Config* config) {
  size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set '" + assignment + "': expected key.path=value");
  }
  SetKey("--set", assignment.substr(0, eq), assignment.substr(eq + 1), config);
}

void SetConfigKey(const std::string& source, const std::string& key, const std::string& value,
                  Config* config) {
  SetKey(source, key, value, config);
}

void Validate(const Config& c) {
  auto check_range = [](const std::string& key, const Range& r) {
    if (r.min > r.max) {
      throw ConfigError("config: key '" + key + "' needs min <= max, got min " +
                        FormatNumber(r.min) + " > max " + FormatNumber(r.max));
    }
  };
  const HumanConfig& h = c.human;
  check_range("human.walk_speed", h.walk_speed);
  check_range("human.pick_s", h.pick_s);
  check_range("human.load_s", h.load_s);
  check_range("human.close_lid_s", h.close_lid_s);
  check_range("human.place_box_s", h.place_box_s);
  check_range("human.desk_s", h.desk_s);
  check_range("human.weight_restock", h.weight_restock);
  check_range("human.weight_close_lid", h.weight_close_lid);
  check_range("human.weight_bring_box", h.weight_bring_box);
  check_range("human.weight_desk", h.weight_desk);
  if (c.process.feeder_initial > c.process.feeder_capacity) {
    throw ConfigError("config: key 'process.feeder_initial' must be <= process.feeder_capacity (" +
                      std::to_string(c.process.feeder_capacity) + ")");
  }
  // randomized keys: both ends given, min <= max, and a human range stays a range whatever
  // is drawn (the most its min can be is at most the least its max can be)
  for (const auto& [key, r] : c.randomize) {
    if (!r.has_min || !r.has_max) {
      throw ConfigError("config: key 'randomize." + key + "' needs both min and max");
    }
    check_range("randomize." + key, r.range);
  }
  auto bound = [&](const std::string& key, bool upper) {
    auto it = c.randomize.find(key);
    if (it != c.randomize.end()) return upper ? it->second.range.max : it->second.range.min;
    double v = 0;
    ParseDouble(FindParam(key)->get(c), &v);
    return v;
  };
  for (const auto& [key, r] : c.randomize) {
    const size_t dot = key.rfind('.');
    if (key.compare(dot + 1, std::string::npos, "min") != 0) continue;
    const std::string range = key.substr(0, dot);
    if (!FindParam(range + ".max")) continue;
    if (bound(range + ".min", true) > bound(range + ".max", false)) {
      throw ConfigError("config: key 'randomize." + key + "' may draw above " + range + ".max (" +
                        FormatNumber(bound(range + ".max", false)) + "); keep randomize." + key +
                        ".max <= the least " + range + ".max");
    }
  }
  for (const auto& [key, r] : c.randomize) {
    const size_t dot = key.rfind('.');
    if (key.compare(dot + 1, std::string::npos, "max") != 0) continue;
    const std::string range = key.substr(0, dot);
    if (!FindParam(range + ".min") || c.randomize.count(range + ".min")) continue;
    if (bound(range + ".min", true) > bound(range + ".max", false)) {
      throw ConfigError("config: key 'randomize." + key + "' may draw below " + range + ".min (" +
                        FormatNumber(bound(range + ".min", true)) + "); keep randomize." + key +
                        ".min >= " + range + ".min");
    }
  }
  if (c.learner.total_steps == 0 && c.learner.imitation_rounds == 0) {
    throw ConfigError(
        "config: key 'learner.total_steps' may be 0 only with learner.imitation_rounds > 0 "
        "(nothing would be trained)");
  }
  if (c.process.order_crates_a + c.process.order_crates_b < 1) {
    throw ConfigError(
        "config: keys 'process.order_crates_a' + 'process.order_crates_b' must be >= 1");
  }
  if (c.human_source.source == HumanSource::kFsm && !c.human_source.trace.empty()) {
    throw ConfigError("config: key 'human.trace' is set ('" + Echo(c.human_source.trace) +
                      "') but human.source is fsm, which would ignore it; set human.source=trace "
                      "to replay it, or drop human.trace");
  }
  if (!c.ssm_stopping.table.empty() && c.ssm.model != SsmModel::kIso15066Speed) {
    throw ConfigError("config: key 'ssm.stopping_table' is set ('" + Echo(c.ssm_stopping.table) +
                      "') but ssm.model is not iso15066_speed, which alone reads it; set "
                      "ssm.model=iso15066_speed, or drop ssm.stopping_table");
  }
  // a stopping table holds for the one stop ramp it was measured with
  if (!c.ssm_stopping.table.empty() && c.randomize.count("ssm.t_stop") > 0) {
    throw ConfigError(
        "config: key 'randomize.ssm.t_stop' draws the stop ramp per episode, but "
        "ssm.stopping_table ('" +
        Echo(c.ssm_stopping.table) +
        "') holds for the one ramp it was measured with; drop randomize.ssm.t_stop, "
        "or ssm.stopping_table");
  }
  if (c.human_source.source == HumanSource::kTrace && c.human_source.trace.empty()) {
    throw ConfigError("config: key 'human.trace' must name a CSV file when human.source is trace");
  }
  if (c.learner.critic_input == CriticInput::kOracle &&
      c.perception.mode == PerceptionMode::kOracle) {
    throw ConfigError(
        "config: key 'learner.critic_input' is oracle but perception.mode is oracle, whose "
        "observation already holds the oracle fields; set perception.mode=tracked (or seed) for "
        "an asymmetric actor-critic, or learner.critic_input=observation");
  }
  if (c.learner.intent_curriculum_steps > 0 && c.perception.mode != PerceptionMode::kTracked) {
    throw ConfigError(
        "config: key 'learner.intent_curriculum_steps' is a curriculum from oracle to tracked "
        "fields and needs perception.mode=tracked (this config: " +
        std::string(PerceptionModeName(c.perception.mode)) + "); set it to 0 or track the human");
  }
  // the tracker measures at control ticks and holds the measurements still in flight
  const PerceptionConfig& pc = c.perception;
  if (pc.rate_hz * c.env.control_dt > 1 + 1e-9) {
    throw ConfigError("config: key 'perception.rate_hz' must be <= 1 / env.control_dt (" +
                      FormatNumber(1 / c.env.control_dt) + "), got " + FormatNumber(pc.rate_hz));
  }
  if (pc.latency_s * pc.rate_hz > kMaxMeasurementsInFlight) {
    throw ConfigError("config: keys 'perception.latency_s' x 'perception.rate_hz' must be <= " +
                      std::to_string(kMaxMeasurementsInFlight) + " (measurements in flight), got " +
                      FormatNumber(pc.latency_s * pc.rate_hz));
  }
}

Config LoadConfig(const std::string& file, const std::vector<std::string>& overrides) {
  Config config;
  ApplyYaml(DefaultConfigYaml(), "embedded default config", &config);
  if (!file.empty()) ApplyYamlFile(file, &config);
  for (const std::string& o : overrides) ApplyOverride(o, &config);
  Validate(config);
  return config;
}

std::vector<ConfigKeyInfo> DescribeConfig(const Config& config) {
  std::vector<ConfigKeyInfo> out;
  for (const Param& p : Schema()) {
    out.push_back({p.key, p.note.empty() ? p.range : p.range + " (" + p.note + ")", p.get(config)});
  }
  std::string drawn;
  for (const auto& [key, r] : config.randomize) {
    drawn += (drawn.empty() ? "" : ", ") + key + " in [" + FormatNumber(r.range.min) + ", " +
             FormatNumber(r.range.max) + "]";
  }
  out.push_back({"randomize", kRandomizeRange, drawn.empty() ? "none" : drawn});
  return out;
}

Config DrawRandomized(const Config& config, uint64_t seed) {
  Config out = config;
  if (config.randomize.empty()) return out;
  Rng rng(seed ^ 0x52414e444f4d495aULL);  // "RANDOMIZ": a stream apart from the human's
  for (const auto& [key, r] : config.randomize) {
    const Param* p = FindParam(key);
    char text[64];
    if (p->kind == Param::kInteger) {
      const long lo = std::lround(std::ceil(r.range.min)),
                 hi = std::lround(std::floor(r.range.max));
      const long v = lo + static_cast<long>(rng.Next() % static_cast<uint64_t>(hi - lo + 1));
      std::snprintf(text, sizeof(text), "%ld", v);
    } else {
      std::snprintf(text, sizeof(text), "%.17g", rng.Uniform(r.range));
    }
    p->set(&out, text);
  }
  return out;
}

bool ConfigNumber(const Config& config, const std::string& key, double* value) {
  const Param* p = FindParam(key);
  if (!p || !p->number) return false;
  *value = p->number(config);
  return true;
}

std::string ToYaml(const Config& config) {
  // nest dotted keys back into sections, keeping schema order
  std::ostringstream out;
  std::vector<std::string> open;
  for (const Param& p : Schema()) {
    std::vector<std::string> parts;
    std::stringstream ss(p.key);
    for (std::string s; std::getline(ss, s, '.');) parts.push_back(s);
    size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) {
      ++common;
    }
    open.resize(common);
    for (size_t i = common; i + 1 < parts.size(); ++i) {
      out << std::string(2 * i, ' ') << parts[i] << ":\n";
      open.push_back(parts[i]);
    }
    std::string v = p.get(config);
    if (v.empty()) v = "\"\"";
    out << std::string(2 * (parts.size() - 1), ' ') << parts.back() << ": " << v << "\n";
  }
  if (!config.process.cell_parameters.empty()) {
    out << "cell:\n";
    for (const auto& [name, v] : config.process.cell_parameters) {
      std::ostringstream number;
      number.precision(17);
      number << v;
      out << "  " << name << ": " << number.str() << "\n";
    }
  }
  if (!config.randomize.empty()) {
    out << "randomize:\n";
    for (const auto& [key, r] : config.randomize) {
      out << "  " << key << ": {min: " << FormatNumber(r.range.min)
          << ", max: " << FormatNumber(r.range.max) << "}\n";
    }
  }
  return out.str();
}

}  // namespace hrc
