// Hostile values through the real binaries (docs/apps.md, "Exit codes"): values that are finite
// but mean nothing (a stop time per m/s of 1e308, a human at 40 m/s) are refused naming the
// bound, its unit and what it stands for; an error line keeps its meaning whatever bytes the
// input holds (a NUL byte is escaped, the rule after it kept); a malformed --remote URL is bad
// input (exit 2), a well-formed one with no server an I/O failure (exit 3).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app_runner.h"

namespace {

using hrc_test::ExpectFailure;
using hrc_test::kExitBadInput;
using hrc_test::kExitIoFault;
using hrc_test::Outcome;
using hrc_test::Slurp;
using hrc_test::Temp;

const std::string kCommission = std::string(HRC_SOURCE_DIR) + "/configs/commission.yaml";
const std::string kTable = std::string(HRC_SOURCE_DIR) + "/configs/stopping/default.csv";

// the committed stopping table with cell `column` of its 5th line (4th row) set to `value`
std::string TableWith(const std::string& name, int column, const std::string& value) {
  std::string csv = Slurp(kTable);
  size_t line = 0;
  for (int k = 1; k < 5; ++k) line = csv.find('\n', line) + 1;
  size_t cell = line;
  for (int k = 0; k < column; ++k) cell = csv.find(',', cell) + 1;
  const size_t end = csv.find_first_of(",\n", cell);
  csv.replace(cell, end - cell, value);
  return Temp(name, csv);
}

// expects every byte of `o`'s output to be printable (no NUL or other control byte cut it)
void ExpectPrintable(const Outcome& o) {
  for (size_t i = 0; i + 1 < o.output.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(o.output[i]);
    EXPECT_TRUE(c >= 0x20 && c != 0x7f) << "byte " << int(c) << " at " << i << ": " << o.output;
  }
}

// --- bounds -------------------------------------------------------------------------------

TEST(HostileBoundsTest, AStoppingTableOf1e308IsRefusedNamingFileLineColumnAndBound) {
  // the stop time per m/s (the last column) of 1e308: accepted by a rule of >= 0 alone, the
  // robot then crawled through a run that exited 0
  const std::string path = TableWith("ratio_1e308.csv", 12, "1e308");
  Outcome o = ExpectFailure(
      "hrc_eval --episodes 1 --config " + kCommission + " --set ssm.stopping_table=" + path,
      kExitBadInput,
      {"error: " + path +
       ":5: column 'stop_ratio_s': 1e308 is not in [0, 10] s per m/s (a point "
       "that slows down covers less than its onset speed times the longest "
       "stop)"});
  EXPECT_EQ(o.output.find("episodes in"), std::string::npos) << o.output;
  // every other numeric column is bounded too, and names its bound
  const std::vector<std::pair<int, std::string>> columns = {
      {1, "column 'mass_kg': 1e308 is not in [0, 12.5] kg"},
      {4, "column 'speed_share': 1e308 is not in [0, 1] (a share of the axis's speed limit)"},
      {5, "column 't_stop_s': 1e308 is not in [0.02, 2] s"},
      {6, "column 'tcp_speed': 1e308 is not in [0, 20] m/s"},
      {7, "column 'worst_speed': 1e308 is not in [0, 20] m/s"},
      {8, "column 'stop_time_s': 1e308 is not in [0, 10] s"},
      {9, "column 'tcp_distance': 1e308 is not in [0, 10] m"},
      {10, "column 'worst_distance': 1e308 is not in [0, 10] m"}};
  for (const auto& [column, words] : columns) {
    const std::string p = TableWith("column_" + std::to_string(column) + ".csv", column, "1e308");
    ExpectFailure(
        "hrc_eval --episodes 1 --config " + kCommission + " --set ssm.stopping_table=" + p,
        kExitBadInput, {p + ":5: " + words});
  }
  // the committed table itself is within every bound
  EXPECT_EQ(hrc_test::RunApp("hrc_eval --config " + kCommission + " --print-config").status, 0);
}

TEST(HostileBoundsTest, ConfigValuesOutsideTheirBoundNameTheUnitAndTheReason) {
  ExpectFailure("hrc_eval --set ssm.v_human=40", kExitBadInput,
                {"--set: key 'ssm.v_human' expects a number in [0, 5], got '40' (m/s; ISO 13855 "
                 "assumes 1.6 to 2, and 5 is a human running)"});
  ExpectFailure("hrc_eval --set process.crate_mass=1e308", kExitBadInput,
                {"'process.crate_mass' expects a number in [0, 12.5], got '1e308' (kg; at most "
                 "12.5, the UR10e-class arm's rated payload)"});
  const std::string yaml = Temp("t_stop_huge.yaml", "ssm:\n  t_stop: 1e308\n");
  ExpectFailure("hrc_eval --config " + yaml, kExitBadInput,
                {yaml + ": key 'ssm.t_stop' expects a number in [0.02, 2], got '1e308' (s; T_s"});
}

TEST(HostileBoundsTest, TracesOfImpossibleTimesAndSpeedsAreRefused) {
  const std::string late = Temp("late_trace.csv", "t,x,y\n0,0,-1\n1e308,0,-1\n");
  ExpectFailure("hrc_eval --episodes 1 --set human.source=trace --set human.trace=" + late,
                kExitBadInput,
                {late + ":3: t 1e+308 is not in [0, 36000] s (after the longest episode"});
  const std::string fast = Temp("fast_trace.csv", "t,x,y\n0,0,-1\n0.1,4,-1\n");
  ExpectFailure("hrc_eval --episodes 1 --set human.source=trace --set human.trace=" + fast,
                kExitBadInput,
                {fast + ":3: the human moves at 40 m/s",
                 "not in [0, 12.5] m/s (faster than any "
                 "human has run)"});
}

// --- error lines keep their meaning --------------------------------------------------------

TEST(HostileBoundsTest, ANulByteInATraceKeepsTheValuesEndAndTheRule) {
  const std::string path =
      Temp("nul_trace.csv", std::string("t,x,y\n0,0,-1\n1,0.5\0junk,-1\n", 27));
  Outcome o =
      ExpectFailure("hrc_eval --episodes 1 --set human.source=trace --set human.trace=" + path,
                    kExitBadInput, {path + ":3: x is not a finite number ('0.5\\x00junk')"});
  ExpectPrintable(o);
  // in a task name: the list of names after it is kept
  const std::string task = Temp("nul_task.csv", std::string("t,x,y,task\n0,0,-1,desk\0work\n", 28));
  o = ExpectFailure("hrc_eval --episodes 1 --set human.source=trace --set human.trace=" + task,
                    kExitBadInput,
                    {task + ":2: unknown task 'desk\\x00work' (one of: ", "desk work, or empty)"});
  ExpectPrintable(o);
}

TEST(HostileBoundsTest, ANulByteInAStoppingTableOrAConfigIsEscaped) {
  const std::string table = TableWith("nul_table.csv", 8, std::string("0.3\0x", 5));
  Outcome o = ExpectFailure(
      "hrc_eval --episodes 1 --config " + kCommission + " --set ssm.stopping_table=" + table,
      kExitBadInput,
      {table + ":5: column 'stop_time_s': '0.3\\x00x' is not a number (expected one in [0, 10] s "
               "(no protective stop"});
  ExpectPrintable(o);
  // a raw NUL byte in a config file: named with its line (yaml-cpp alone reported a bad hex
  // number or an unknown escape)
  const std::string raw = Temp("nul_raw.yaml", std::string("ssm:\n  v_human: 1.6\0x\n", 22));
  o = ExpectFailure("hrc_eval --config " + raw, kExitBadInput,
                    {raw + ": line 2: control byte \\x00 (a config is YAML text"});
  ExpectPrintable(o);
  // a NUL escaped in YAML ("\0") inside a path would open another file: refused
  const std::string escaped =
      Temp("nul_path.yaml", "human:\n  source: trace\n  trace: \"" + table + "\\0.csv\"\n");
  o = ExpectFailure("hrc_eval --config " + escaped, kExitBadInput,
                    {"key 'human.trace' expects", "got '" + table + "\\x00.csv'",
                     "(a NUL byte would end the name early"});
  ExpectPrintable(o);
}

TEST(HostileBoundsTest, AMalformedRemoteUrlIsBadInputAndAnAbsentServerAnIoFailure) {
  const std::vector<std::pair<std::string, std::string>> malformed = {
      {"127.0.0.1:8080", "no scheme"},
      {"garbage", "no scheme"},
      {"ftp://127.0.0.1:8080", "scheme 'ftp'"},
      {"https://127.0.0.1:8443", "scheme 'https'"},
      {"http://127.0.0.1", "no :PORT after the host"},
      {"http://:8080", "no host"},
      {"http://127.0.0.1:99999", "port '99999' is not an integer in [1, 65535]"},
      {"http://127.0.0.1:0", "port '0' is not an integer in [1, 65535]"},
      {"http://127.0.0.1:80x", "port '80x' is not an integer in [1, 65535]"},
      {"http://127.0.0.1:8080/v1/act", "port '8080/v1/act'"},
      {"http://bad host:8080", "host 'bad host' is not a name or an address"},
      {"http://[::1:8080", "an IPv6 host without its closing ']'"},
  };
  for (const auto& [url, problem] : malformed) {
    Outcome o = ExpectFailure("hrc_eval --episodes 1 --remote '" + url + "'", kExitBadInput,
                              {"--remote '" + url +
                               "': expected a URL of the form "
                               "http://HOST:PORT (" +
                               problem});
    EXPECT_EQ(o.output.find("no answer"), std::string::npos) << o.output;
  }
  // well formed, nobody listening: no answer (port 1 is never served here)
  ExpectFailure("hrc_eval --episodes 1 --remote http://127.0.0.1:1", kExitIoFault,
                {"--remote http://127.0.0.1:1: no answer"});
  ExpectFailure("hrc_eval --episodes 1 --remote http://127.0.0.1:1/", kExitIoFault, {"no answer"});
}

}  // namespace
