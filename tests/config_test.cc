#include "hrc/base/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <string>

namespace hrc {
namespace {

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, EmbeddedDefaultsMatchStructDefaults) {
  Config from_yaml = LoadConfig("", {});
  Config plain;
  EXPECT_EQ(ToYaml(from_yaml), ToYaml(plain));
}

TEST(ConfigTest, OverrideSetsTypedValues) {
  Config c = LoadConfig("", {"ssm.v_human=2.0", "env.physics=dynamic", "process.box_capacity=4",
                             "env.terminate_on_halt=true", "human.walk_speed.min=0.5"});
  EXPECT_DOUBLE_EQ(c.ssm.v_human, 2.0);
  EXPECT_EQ(c.env.physics, Physics::kDynamic);
  EXPECT_EQ(c.process.box_capacity, 4);
  EXPECT_TRUE(c.env.terminate_on_halt);
  EXPECT_DOUBLE_EQ(c.human.walk_speed.min, 0.5);
}

TEST(ConfigTest, UnknownKeyNamesSourceAndKey) {
  std::string m = Message([] { LoadConfig("", {"ssm.v_humann=1"}); });
  EXPECT_NE(m.find("--set"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown key 'ssm.v_humann'"), std::string::npos) << m;
}

TEST(ConfigTest, WrongTypeNamesAcceptedRange) {
  std::string m = Message([] { LoadConfig("", {"ssm.v_human=fast"}); });
  EXPECT_NE(m.find("'ssm.v_human' expects a number in [0, 5], got 'fast'"), std::string::npos) << m;
  m = Message([] { LoadConfig("", {"process.box_capacity=2.5"}); });
  EXPECT_NE(m.find("an integer in [1, 6]"), std::string::npos) << m;
  m = Message([] { LoadConfig("", {"env.physics=fast"}); });
  EXPECT_NE(m.find("dynamic | kinematic"), std::string::npos) << m;
}

TEST(ConfigTest, OutOfRangeValueIsRejected) {
  std::string m = Message([] { LoadConfig("", {"ssm.t_stop=-1"}); });
  EXPECT_NE(m.find("'ssm.t_stop' expects a number in [0.02, 2], got '-1'"), std::string::npos) << m;
}

TEST(ConfigTest, EveryPerceptionModeIsAcceptedAndNamed) {
  for (const char* name : {"oracle", "tracked", "seed"}) {
    const Config c = LoadConfig("", {std::string("perception.mode=") + name});
    EXPECT_STREQ(PerceptionModeName(c.perception.mode), name);
    // the key reads back as it was set
    Config back;
    ApplyYaml(ToYaml(c), "roundtrip", &back);
    EXPECT_EQ(back.perception.mode, c.perception.mode) << name;
  }
  EXPECT_EQ(LoadConfig("", {"perception.mode=seed"}).perception.mode, PerceptionMode::kSeed);
  EXPECT_STREQ(PerceptionModeName(PerceptionMode::kSeed), "seed");
}

TEST(ConfigTest, BadPerceptionValuesAreNamed) {
  auto error = [](std::vector<std::string> overrides) {
    return Message([&] { LoadConfig("", overrides); });
  };
  std::string m = error({"perception.mode=camera"});
  EXPECT_NE(m.find("'perception.mode' expects oracle | tracked | seed, got 'camera'"),
            std::string::npos)
      << m;
  m = error({"perception.noise_std=-0.1"});
  EXPECT_NE(m.find("'perception.noise_std' expects a number in [0, 1]"), std::string::npos) << m;
  m = error({"perception.dropout_prob=0.9"});
  EXPECT_NE(m.find("'perception.dropout_prob' expects a number in [0, 0.5]"), std::string::npos)
      << m;
  // at most one measurement per control tick (0.02 s: 50 Hz)
  m = error({"perception.rate_hz=100"});
  EXPECT_NE(m.find("'perception.rate_hz' must be <= 1 / env.control_dt (50), got 100"),
            std::string::npos)
      << m;
  EXPECT_EQ(error({"perception.rate_hz=100", "env.control_dt=0.01"}), "");
  // more measurements in flight than the tracker holds
  m = error({"perception.latency_s=2", "perception.rate_hz=50"});
  EXPECT_NE(m.find("'perception.latency_s' x 'perception.rate_hz' must be <= 60"),
            std::string::npos)
      << m;
}

TEST(ConfigTest, OracleCriticNeedsAnObservationWithoutTheOracleFields) {
  auto error = [](std::vector<std::string> overrides) {
    return Message([&] { LoadConfig("", overrides); });
  };
  std::string m = error({"learner.critic_input=oracle"});
  EXPECT_NE(m.find("'learner.critic_input' is oracle but perception.mode is oracle"),
            std::string::npos)
      << m;
  EXPECT_EQ(error({"learner.critic_input=oracle", "perception.mode=tracked"}), "");
  // the seed layout lacks the task and the time left: an asymmetric critic may read them
  EXPECT_EQ(error({"learner.critic_input=oracle", "perception.mode=seed"}), "");
  m = error({"learner.critic_input=privileged"});
  EXPECT_NE(m.find("'learner.critic_input' expects observation | oracle, got 'privileged'"),
            std::string::npos)
      << m;
}

TEST(ConfigTest, IntentCurriculumNeedsTrackedPerception) {
  auto error = [](std::vector<std::string> overrides) {
    return Message([&] { LoadConfig("", overrides); });
  };
  for (const char* mode : {"oracle", "seed"}) {
    const std::string m =
        error({"learner.intent_curriculum_steps=1000", std::string("perception.mode=") + mode});
    EXPECT_NE(m.find("'learner.intent_curriculum_steps' is a curriculum from oracle to tracked "
                     "fields and needs perception.mode=tracked (this config: " +
                     std::string(mode) + ")"),
              std::string::npos)
        << m;
  }
  EXPECT_EQ(error({"learner.intent_curriculum_steps=1000", "perception.mode=tracked"}), "");
  EXPECT_NE(error({"learner.intent_curriculum_steps=-1"}).find("expects an integer in [0, "),
            std::string::npos);
}

TEST(ConfigTest, MalformedYamlGivesLine) {
  Config c;
  std::string m = Message([&] { ApplyYaml("ssm:\n  v_human: [1,\n", "bad.yaml", &c); });
  EXPECT_NE(m.find("bad.yaml: malformed YAML at line"), std::string::npos) << m;
}

TEST(ConfigTest, SectionGivenAsValueIsRejected) {
  Config c;
  std::string m = Message([&] { ApplyYaml("ssm: 3\n", "x.yaml", &c); });
  EXPECT_NE(m.find("x.yaml: unknown key 'ssm'"), std::string::npos) << m;
  m = Message([&] { ApplyYaml("ssm:\n  v_human: [1, 2]\n", "x.yaml", &c); });
  EXPECT_NE(m.find("got a list"), std::string::npos) << m;
}

TEST(ConfigTest, MissingFileIsNamed) {
  std::string m = Message([] { LoadConfig("/nonexistent/cfg.yaml", {}); });
  EXPECT_NE(m.find("/nonexistent/cfg.yaml: cannot read config file"), std::string::npos) << m;
}

TEST(ConfigTest, FolderGivenAsConfigFileIsRejected) {
  std::string m = Message([] { LoadConfig(testing::TempDir(), {}); });
  EXPECT_NE(m.find(": cannot read config file (a directory)"), std::string::npos) << m;
}

TEST(ConfigTest, DuplicateKeysAndSectionsAreRejected) {
  Config c;
  std::string m = Message([&] { ApplyYaml("ssm:\n  v_human: 1\n  v_human: 2\n", "d.yaml", &c); });
  EXPECT_EQ(m, "d.yaml: line 3: duplicate key 'ssm.v_human' (first given at line 2)");
  m = Message([&] { ApplyYaml("ssm:\n  v_human: 1\nssm:\n  t_stop: 1\n", "d.yaml", &c); });
  EXPECT_EQ(m, "d.yaml: line 3: duplicate key 'ssm' (first given at line 1)");
  // the same leaf name in two sections is no duplicate
  EXPECT_NO_THROW(
      ApplyYaml("human:\n  desk_s: {min: 50, max: 60}\nrender:\n  fps: 30\n", "ok.yaml", &c));
}

TEST(ConfigTest, RangeMinAboveMaxIsRejected) {
  std::string m = Message([] { LoadConfig("", {"human.desk_s.min=100", "human.desk_s.max=50"}); });
  EXPECT_NE(m.find("'human.desk_s' needs min <= max"), std::string::npos) << m;
}

TEST(ConfigTest, BadAssignmentSyntax) {
  std::string m = Message([] { LoadConfig("", {"ssm.v_human"}); });
  EXPECT_NE(m.find("expected key.path=value"), std::string::npos) << m;
}

TEST(ConfigTest, FileAppliesOverDefaultsAndRoundTrips) {
  std::string path = testing::TempDir() + "/hrc_config_test.yaml";
  {
    std::ofstream out(path);
    out << "ssm:\n  model: zones\n  slow_margin: 0.5\nreward:\n  lambda: 0\n";
  }
  Config c = LoadConfig(path, {"reward.lambda=2"});
  EXPECT_EQ(c.ssm.model, SsmModel::kZones);
  EXPECT_DOUBLE_EQ(c.ssm.slow_margin, 0.5);
  EXPECT_DOUBLE_EQ(c.reward.lambda, 2);  // --set wins over the file
  Config back;
  ApplyYaml(ToYaml(c), "roundtrip", &back);
  EXPECT_EQ(ToYaml(back), ToYaml(c));
}

TEST(ConfigTest, DescribeListsEveryKeyWithRange) {
  auto keys = DescribeConfig(Config{});
  bool found = false;
  for (const auto& k : keys) {
    EXPECT_FALSE(k.range.empty()) << k.key;
    found |= k.key == "reward.lambda";
  }
  EXPECT_TRUE(found);
}

TEST(ConfigRandomizeTest, RangesParseFromYamlAndSetAndRoundTrip) {
  const std::string path = ::testing::TempDir() + "/randomize.yaml";
  std::ofstream(path) << "randomize:\n  ssm.v_human: {min: 1.0, max: 2.4}\n"
                         "  human:\n    walk_speed.max: {min: 1.4, max: 2.0}\n";
  Config c = LoadConfig(
      path, {"randomize.human.low_feeder_level.min=2", "randomize.human.low_feeder_level.max=6"});
  ASSERT_EQ(c.randomize.size(), 3u);
  EXPECT_DOUBLE_EQ(c.randomize.at("ssm.v_human").range.max, 2.4);
  EXPECT_DOUBLE_EQ(c.randomize.at("human.walk_speed.max").range.min, 1.4);
  Config again;
  ApplyYaml(ToYaml(c), "round trip", &again);
  EXPECT_EQ(ToYaml(again), ToYaml(c));
  const std::vector<ConfigKeyInfo> keys = DescribeConfig(c);
  EXPECT_EQ(keys.back().key, "randomize");
  EXPECT_NE(keys.back().value.find("ssm.v_human in [1, 2.4]"), std::string::npos);
  EXPECT_EQ(DescribeConfig(Config()).back().value, "none");
  EXPECT_EQ(DescribeConfig(c).size(), DescribeConfig(Config()).size());
}

TEST(ConfigRandomizeTest, BadRandomizeKeysAreNamed) {
  auto error = [](std::vector<std::string> overrides) {
    return Message([&] { LoadConfig("", overrides); });
  };
  // not a human.* / ssm.* number
  EXPECT_NE(
      error({"randomize.reward.lambda.min=0"}).find("unknown key 'randomize.reward.lambda.min'"),
      std::string::npos);
  EXPECT_NE(error({"randomize.ssm.model.min=1"}).find("unknown key"), std::string::npos);
  EXPECT_NE(error({"randomize.ssm.v_human.mid=1"}).find("unknown key"), std::string::npos);
  // outside what the key itself accepts
  std::string m = error({"randomize.ssm.v_human.max=9", "randomize.ssm.v_human.min=1"});
  EXPECT_NE(m.find("'randomize.ssm.v_human.max' expects a number in [0, 5]"), std::string::npos)
      << m;
  EXPECT_NE(error({"randomize.human.low_feeder_level.min=2.5"}).find("an integer"),
            std::string::npos);
  // one end only, or min above max
  m = error({"randomize.ssm.v_human.min=1"});
  EXPECT_NE(m.find("'randomize.ssm.v_human' needs both min and max"), std::string::npos) << m;
  m = error({"randomize.ssm.v_human.min=2", "randomize.ssm.v_human.max=1"});
  EXPECT_NE(m.find("min <= max"), std::string::npos) << m;
  // a human range that a draw could turn upside down
  m = error({"randomize.human.walk_speed.min.min=1.0", "randomize.human.walk_speed.min.max=1.6"});
  EXPECT_NE(m.find("may draw above human.walk_speed.max"), std::string::npos) << m;
  m = error({"randomize.human.walk_speed.max.min=0.5", "randomize.human.walk_speed.max.max=1.6"});
  EXPECT_NE(m.find("may draw below human.walk_speed.min"), std::string::npos) << m;
  // a list instead of a number
  const std::string path = ::testing::TempDir() + "/randomize_list.yaml";
  std::ofstream(path) << "randomize:\n  ssm.v_human: [1, 2]\n";
  m = Message([&] { LoadConfig(path, {}); });
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("'randomize.ssm.v_human' expects a number, got a list"), std::string::npos) << m;
}

TEST(ConfigRandomizeTest, DrawsStayInRangeAndDependOnlyOnTheSeed) {
  Config c = LoadConfig(
      "", {"randomize.ssm.v_human.min=1", "randomize.ssm.v_human.max=2.4",
           "randomize.human.low_feeder_level.min=2", "randomize.human.low_feeder_level.max=5"});
  std::set<int> levels;
  double lo = 9, hi = 0;
  for (uint64_t seed = 0; seed < 400; ++seed) {
    Config d = DrawRandomized(c, seed);
    lo = std::min(lo, d.ssm.v_human);
    hi = std::max(hi, d.ssm.v_human);
    levels.insert(d.human.low_feeder_level);
    EXPECT_EQ(d.ssm.v_robot, c.ssm.v_robot);  // keys not randomized stay
    EXPECT_EQ(DrawRandomized(c, seed).ssm.v_human, d.ssm.v_human);
  }
  EXPECT_GE(lo, 1.0);
  EXPECT_LE(hi, 2.4);
  EXPECT_LT(lo, 1.05);
  EXPECT_GT(hi, 2.35);
  EXPECT_EQ(levels, (std::set<int>{2, 3, 4, 5}));
  EXPECT_EQ(ToYaml(DrawRandomized(Config(), 7)), ToYaml(Config()));
}

}  // namespace
}  // namespace hrc

namespace hrc {
namespace {

// every numeric key is bounded above and below, and names its unit and what its bounds stand for
TEST(ConfigBoundsTest, EveryNumericKeyHasTwoFiniteBoundsAndANote) {
  for (const ConfigKeyInfo& k : DescribeConfig(Config())) {
    const bool numeric = k.range.rfind("a number in [", 0) == 0 ||
                         k.range.rfind("an integer in [", 0) == 0 ||
                         k.range.rfind("an even integer in [", 0) == 0;
    if (!numeric) continue;
    const size_t open = k.range.find('['), comma = k.range.find(", ", open),
                 close = k.range.find(']', comma);
    ASSERT_NE(close, std::string::npos) << k.key << ": " << k.range;
    const double lo = std::stod(k.range.substr(open + 1, comma - open - 1)),
                 hi = std::stod(k.range.substr(comma + 2, close - comma - 2));
    EXPECT_TRUE(std::isfinite(lo) && std::isfinite(hi) && lo < hi) << k.key << ": " << k.range;
    // " (unit; why)" follows the range
    EXPECT_EQ(k.range.compare(close + 1, 2, " ("), 0) << k.key << ": " << k.range;
    EXPECT_EQ(k.range.back(), ')') << k.key << ": " << k.range;
    // a value just above the bound is refused, naming the bound and the note
    const bool integer = k.range[1] == 'n';  // "an integer", "an even integer"
    const std::string above = integer ? std::to_string(static_cast<long long>(hi) + 2)
                                      : std::to_string(hi + std::max(1.0, std::abs(hi)));
    const std::string m = Message([&] { LoadConfig("", {k.key + "=" + above}); });
    EXPECT_NE(
        m.find(k.range.substr(0, close + 1) + ", got '" + above + "'" + k.range.substr(close + 1)),
        std::string::npos)
        << k.key << ": " << m;
  }
}

TEST(ConfigBoundsTest, RefusalsNameTheBoundItsUnitAndItsReason) {
  std::string m = Message([] { LoadConfig("", {"ssm.v_human=40"}); });
  EXPECT_EQ(m,
            "--set: key 'ssm.v_human' expects a number in [0, 5], got '40' (m/s; ISO 13855 "
            "assumes 1.6 to 2, and 5 is a human running)");
  m = Message([] { LoadConfig("", {"ssm.t_stop=1e308"}); });
  EXPECT_NE(m.find("expects a number in [0.02, 2], got '1e308' (s; T_s"), std::string::npos) << m;
  // the arm carries at most its rated payload
  m = Message([] { LoadConfig("", {"process.crate_mass=13"}); });
  EXPECT_NE(m.find("'process.crate_mass' expects a number in [0, 12.5], got '13' (kg; at most "
                   "12.5, the UR10e-class arm's rated payload)"),
            std::string::npos)
      << m;
  EXPECT_EQ(LoadConfig("", {"process.crate_mass=12.5"}).process.crate_mass, 12.5);
  // a randomized key names its target's bound and note
  m = Message([] { LoadConfig("", {"randomize.ssm.v_human.max=9"}); });
  EXPECT_NE(m.find("expects a number in [0, 5] (as 'ssm.v_human'), got '9' (m/s;"),
            std::string::npos)
      << m;
  // --list-keys shows the same note
  for (const ConfigKeyInfo& k : DescribeConfig(Config())) {
    if (k.key == "ssm.v_human") {
      EXPECT_EQ(k.range,
                "a number in [0, 5] (m/s; ISO 13855 assumes 1.6 to 2, and 5 is a human "
                "running)");
    }
  }
}

TEST(ConfigBoundsTest, NulBytesAreEscapedAndNamesWithThemRefused) {
  // a value with a NUL byte: the error line keeps the value's end and the rule
  const std::string nul_value = std::string("1.6\0garbage", 11);
  std::string m = Message([&] { LoadConfig("", {"ssm.v_human=" + nul_value}); });
  EXPECT_EQ(m.find('\0'), std::string::npos);
  EXPECT_NE(m.find("got '1.6\\x00garbage' (m/s;"), std::string::npos) << m;
  // a path with a NUL byte would open another file: refused, named, escaped
  Config c;
  m = Message([&] { ApplyYaml("human:\n  trace: \"a.csv\\0b\"\n", "t.yaml", &c); });
  EXPECT_EQ(m,
            "t.yaml: key 'human.trace' expects a CSV file of the human's trajectory (columns t, "
            "x, y and optionally task), or empty, got 'a.csv\\x00b' (a NUL byte would end the "
            "name early: no file or policy name holds one)");
  for (const char* key : {"env.mjcf", "ssm.stopping_table", "planner.base", "render.camera",
                          "learner.imitation_teacher"}) {
    m = Message([&] { ApplyYaml(std::string(key) + ": \"x\\0y\"\n", "t.yaml", &c); });
    EXPECT_NE(m.find("got 'x\\x00y' (a NUL byte"), std::string::npos) << key << ": " << m;
  }
  // a raw NUL byte (or another control byte) in a config file is named with its line, not
  // read as something else
  m = Message([&] { ApplyYaml(std::string("ssm:\n  v_human: 1.6\0x\n", 22), "t.yaml", &c); });
  EXPECT_EQ(m,
            "t.yaml: line 2: control byte \\x00 (a config is YAML text: no control bytes but "
            "tabs and line breaks)");
  m = Message([&] { ApplyYaml("ssm:\n\tv_human: 1\n\n  \x1b[31m: 1\n", "t.yaml", &c); });
  EXPECT_NE(m.find("t.yaml: line 4: control byte \\x1b"), std::string::npos) << m;
  // a key with a NUL byte is escaped too
  m = Message([&] { ApplyYaml("ssm:\n  \"v_\\0human\": 1\n", "t.yaml", &c); });
  EXPECT_EQ(m, "t.yaml: unknown key 'ssm.v_\\x00human'");
  // a long value keeps its start, its end and the rule after it
  const std::string wide = "1" + std::string(5000, '0') + "x";
  m = Message([&] { LoadConfig("", {"ssm.v_human=" + wide}); });
  EXPECT_LT(m.size(), 600u);
  EXPECT_NE(m.find("0x' (m/s;"), std::string::npos) << m;
}

}  // namespace
}  // namespace hrc
