#include "hrc/twin/stopping.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "hrc/base/config.h"

namespace hrc {
namespace {

StopMeasurement Row(Payload payload, double time, double ratio) {
  StopMeasurement r;
  r.payload = payload;
  r.mass_kg = payload == Payload::kNone ? 0 : 1.5;
  r.extension = "long";
  r.axis = "shoulder_pan";
  r.speed_share = 2.0 / 3;
  r.t_stop_s = 0.25;
  r.tcp_speed = 1.2;
  r.worst_speed = 1.4;
  r.stop_time_s = time;
  r.tcp_distance = 0.2;
  r.worst_distance = 0.25;
  r.worst_point = "payload_box end 1";
  r.stop_ratio_s = ratio;
  return r;
}

std::vector<StopMeasurement> FullTable() {
  std::vector<StopMeasurement> rows;
  for (Payload p : kPayloads) {
    rows.push_back(Row(p, 0.30, 0.16));
    rows.push_back(Row(p, 0.34 + 0.01 * PayloadIndex(p), 0.18 + 0.01 * PayloadIndex(p)));
  }
  return rows;
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path =
      std::string(std::getenv("TEST_TMPDIR") ? std::getenv("TEST_TMPDIR") : "/tmp") +
      "/stopping_test_" + name + ".csv";
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadStoppingTable(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(StoppingTest, RampStopMatchesConstantDeceleration) {
  const StoppingModel s = RampStopping(0.25);
  for (int i = 0; i < kNumPayloads; ++i) {
    EXPECT_EQ(s.time_s[i], 0.25);
    EXPECT_EQ(s.distance_per_speed_s[i], 0.125);  // v T_s / 2 per m/s
  }
}

TEST(StoppingTest, FitTakesTheWorstStopOfEachPayload) {
  const StoppingModel s = FitStopping(FullTable(), "t");
  EXPECT_DOUBLE_EQ(s.time_s[PayloadIndex(Payload::kNone)], 0.34);
  EXPECT_DOUBLE_EQ(s.time_s[PayloadIndex(Payload::kCrate)], 0.37);
  EXPECT_DOUBLE_EQ(s.distance_per_speed_s[PayloadIndex(Payload::kBox)], 0.20);
  std::vector<StopMeasurement> missing = FullTable();
  missing.pop_back();
  missing.pop_back();  // no crate rows
  try {
    FitStopping(missing, "table.csv");
    FAIL() << "a table without crate stops was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "table.csv: no stop measured with payload 'crate' (the table needs every payload: "
              "none, piece, box, crate)");
  }
}

TEST(StoppingTest, CsvRoundTrips) {
  const std::vector<StopMeasurement> rows = FullTable();
  const std::vector<StopMeasurement> back =
      ReadStoppingTable(WriteTemp("round", StoppingCsv(rows)));
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].payload, rows[i].payload);
    EXPECT_EQ(back[i].worst_point, rows[i].worst_point);
    EXPECT_NEAR(back[i].stop_time_s, rows[i].stop_time_s, 1e-6);
    EXPECT_NEAR(back[i].speed_share, rows[i].speed_share, 1e-6);
  }
  const StoppingModel fit = FitStopping(back, "t"), exact = FitStopping(rows, "t");
  for (int i = 0; i < kNumPayloads; ++i) {
    EXPECT_NEAR(fit.time_s[i], exact.time_s[i], 1e-6);
    EXPECT_NEAR(fit.distance_per_speed_s[i], exact.distance_per_speed_s[i], 1e-6);
  }
  const std::string md = StoppingMarkdown(rows);
  EXPECT_NE(md.find("| crate | 1.5 | long | shoulder_pan | 67% |"), std::string::npos) << md;
}

TEST(StoppingTest, BadTablesAreRefusedWithFileAndLine) {
  std::string csv = StoppingCsv(FullTable());
  const std::string header = csv.substr(0, csv.find('\n') + 1);
  const std::string row = "box,1.5,long,elbow,1,0.25,1,1,0.3,0.1,0.1,tcp,0.2\n";
  std::string path = WriteTemp("unknown", header + "bag" + row.substr(3));
  EXPECT_EQ(ErrorOf(path), path + ":2: unknown payload 'bag' (one of: none, piece, box, crate)");
  path = WriteTemp("negative", header + "box,1.5,long,elbow,1,0.25,1,1,-0.3,0.1,0.1,tcp,0.2\n");
  EXPECT_EQ(ErrorOf(path),
            path +
                ":2: column 'stop_time_s': -0.3 is not in [0, 10] s (no protective "
                "stop of an arm takes longer; the twin's loaded arm stops in 1.2 s)");
  std::string no_ratio = header.substr(0, header.rfind(",stop_ratio_s")) + "\n";
  path = WriteTemp("column", no_ratio + row);
  EXPECT_EQ(ErrorOf(path), path +
                               ":1: missing column 'stop_ratio_s' (hrc_commission --csv writes the "
                               "table)");
  path = WriteTemp("short", header + "box,1.5,long\n");
  EXPECT_EQ(ErrorOf(path), path + ":2: 3 values, the header names 13");
  path = WriteTemp("empty", "# nothing\n");
  EXPECT_EQ(ErrorOf(path), path + ": empty stopping table (no header)");
  EXPECT_NE(ErrorOf("/nonexistent/table.csv").find("ssm.stopping_table: "), std::string::npos);
}

// the columns of the row above in order, with the bound of each numeric column (hand-checked
// against docs/ssm.md): payload, mass_kg, extension, axis, speed_share, t_stop_s, tcp_speed,
// worst_speed, stop_time_s, tcp_distance, worst_distance, worst_point, stop_ratio_s
struct Bound {
  int column;
  const char* name;
  const char* range;  // as the error names it: "[lo, hi] unit"
  const char* why;
};
constexpr Bound kBounds[] = {
    {1, "mass_kg", "[0, 12.5] kg", "at most the arm's rated payload, as process.*_mass"},
    {4, "speed_share", "[0, 1]", "a share of the axis's speed limit"},
    {5, "t_stop_s", "[0.02, 2] s", "the range of ssm.t_stop, which the table must match"},
    {6, "tcp_speed", "[0, 20] m/s",
     "faster than any point of the arm moves with the rail and every joint at their highest "
     "speed limits"},
    {7, "worst_speed", "[0, 20] m/s",
     "faster than any point of the arm moves with the rail and every joint at their highest "
     "speed limits"},
    {8, "stop_time_s", "[0, 10] s",
     "no protective stop of an arm takes longer; the twin's loaded arm stops in 1.2 s"},
    {9, "tcp_distance", "[0, 10] m", "farther than the arm reaches along its whole rail"},
    {10, "worst_distance", "[0, 10] m", "farther than the arm reaches along its whole rail"},
    {12, "stop_ratio_s", "[0, 10] s per m/s",
     "a point that slows down covers less than its onset speed times the longest stop"},
};

// the CSV row "box,1.5,long,elbow,1,0.25,1,1,0.3,0.1,0.1,tcp,0.2" with `column` set to `value`
std::string RowWith(int column, const std::string& value) {
  std::vector<std::string> cells = {"box", "1.5", "long", "elbow", "1",   "0.25", "1",
                                    "1",   "0.3", "0.1",  "0.1",   "tcp", "0.2"};
  cells[column] = value;
  std::string row;
  for (size_t i = 0; i < cells.size(); ++i) row += (i ? "," : "") + cells[i];
  return row + "\n";
}

TEST(StoppingTest, EveryNumericColumnIsBoundedAboveAndNamesItsBound) {
  std::string csv = StoppingCsv(FullTable());
  const std::string header = csv.substr(0, csv.find('\n') + 1);
  for (const Bound& b : kBounds) {
    const std::string rule = std::string(b.range) + " (" + b.why + ")";
    // far above: 1e308 (finite, so a >= 0 rule alone accepted it)
    std::string path =
        WriteTemp(std::string("huge_") + b.name, header + RowWith(b.column, "1e308"));
    EXPECT_EQ(ErrorOf(path), path + ":2: column '" + b.name + "': 1e308 is not in " + rule);
    // below
    path = WriteTemp(std::string("below_") + b.name, header + RowWith(b.column, "-1"));
    EXPECT_EQ(ErrorOf(path), path + ":2: column '" + b.name + "': -1 is not in " + rule);
    // not a number, and not finite
    for (const char* bad : {"fast", "inf", "nan", "1.0x"}) {
      path = WriteTemp(std::string("nan_") + b.name, header + RowWith(b.column, bad));
      EXPECT_EQ(ErrorOf(path), path + ":2: column '" + b.name + "': '" + bad +
                                   "' is not a number (expected one in " + rule + ")");
    }
    // the upper bound itself is accepted
    const std::string range = b.range;
    const std::string hi =
        range.substr(range.find(", ") + 2, range.find(']') - range.find(", ") - 2);
    path = WriteTemp(std::string("edge_") + b.name, header + RowWith(b.column, hi));
    EXPECT_EQ(ErrorOf(path), "") << b.name << " = " << hi;
  }
}

TEST(StoppingTest, ANulByteInACellIsEscapedAndTheRuleKept) {
  std::string csv = StoppingCsv(FullTable());
  const std::string header = csv.substr(0, csv.find('\n') + 1);
  const std::string path = WriteTemp("nul", header + RowWith(12, std::string("0.2\0tail", 8)));
  const std::string m = ErrorOf(path);
  EXPECT_EQ(m.find('\0'), std::string::npos);
  EXPECT_EQ(m, path +
                   ":2: column 'stop_ratio_s': '0.2\\x00tail' is not a number (expected one in "
                   "[0, 10] s per m/s (a point that slows down covers less than its onset "
                   "speed times the longest stop))");
  // in a payload name and in the header too
  const std::string named =
      WriteTemp("nul_payload", header + std::string("b\0x", 3) + RowWith(0, ""));
  EXPECT_NE(ErrorOf(named).find("unknown payload 'b\\x00x"), std::string::npos) << ErrorOf(named);
  const std::string column = WriteTemp("nul_header", std::string("pay\0load\n", 9));
  EXPECT_EQ(ErrorOf(column), column + ":1: unknown column 'pay\\x00load'");
}

}  // namespace
}  // namespace hrc
