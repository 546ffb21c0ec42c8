#include "hrc/twin/stopping.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/base/text.h"

namespace hrc {
namespace {

// the table's columns, in the order StoppingCsv writes them
constexpr const char* kColumns[] = {"payload",     "mass_kg",      "extension",      "axis",
                                    "speed_share", "t_stop_s",     "tcp_speed",      "worst_speed",
                                    "stop_time_s", "tcp_distance", "worst_distance", "worst_point",
                                    "stop_ratio_s"};
constexpr int kNumColumns = sizeof(kColumns) / sizeof(kColumns[0]);

// what a numeric column accepts: [lo, hi] in its unit, and what the bounds stand for
struct ColumnBound {
  double lo, hi;
  const char* unit;
  const char* why;
};
// the fastest any point of the arm moves (m/s): the rail and every joint at the highest speed
// limits the config accepts (robot.rail_vmax 3 m/s, robot.joint_vmax 3.2 rad/s on each joint of
// a 1.3 m arm), rounded up
constexpr double kMaxPointSpeed = 20;
// the longest protective stop (s): the twin's arm with a 4 kg crate stops in 1.2 s
constexpr double kMaxStopTime = 10;
// the farthest a stopping point travels (m): the whole rail (3.4 m) and the arm's span each side
constexpr double kMaxStopDistance = 10;
const char* const kSpeedWhy =
    "faster than any point of the arm moves with the rail and every joint at their highest speed "
    "limits";
const char* const kDistanceWhy = "farther than the arm reaches along its whole rail";

// the bound of column k (kColumns order); null for a text column
const ColumnBound* BoundOf(int k) {
  static const ColumnBound kBounds[kNumColumns] = {
      {},  // payload
      {0, kMaxPayloadKg, "kg", "at most the arm's rated payload, as process.*_mass"},
      {},  // extension
      {},  // axis
      {0, 1, "", "a share of the axis's speed limit"},
      {0.02, 2, "s", "the range of ssm.t_stop, which the table must match"},
      {0, kMaxPointSpeed, "m/s", kSpeedWhy},
      {0, kMaxPointSpeed, "m/s", kSpeedWhy},
      {0, kMaxStopTime, "s",
       "no protective stop of an arm takes longer; the twin's loaded arm stops in 1.2 s"},
      {0, kMaxStopDistance, "m", kDistanceWhy},
      {0, kMaxStopDistance, "m", kDistanceWhy},
      {},  // worst_point
      {0, kMaxStopTime, "s per m/s",
       "a point that slows down covers less than its onset speed times the longest stop"},
  };
  return kBounds[k].why ? &kBounds[k] : nullptr;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

}  // namespace

const char* PayloadName(Payload payload) {
  switch (payload) {
    case Payload::kNone:
      return "none";
    case Payload::kPiece:
      return "piece";
    case Payload::kBox:
      return "box";
    case Payload::kCrate:
      return "crate";
  }
  return "?";
}

int PayloadIndex(Payload payload) {
  for (int i = 0; i < kNumPayloads; ++i) {
    if (kPayloads[i] == payload) return i;
  }
  return 0;
}

double PayloadMass(const ProcessConfig& process, Payload payload) {
  switch (payload) {
    case Payload::kNone:
      return 0;
    case Payload::kPiece:
      return process.piece_mass;
    case Payload::kBox:
      return process.box_mass;
    case Payload::kCrate:
      return process.crate_mass;
  }
  return 0;
}

const char* PayloadMassKey(Payload payload) {
  switch (payload) {
    case Payload::kNone:
      return "";
    case Payload::kPiece:
      return "process.piece_mass";
    case Payload::kBox:
      return "process.box_mass";
    case Payload::kCrate:
      return "process.crate_mass";
  }
  return "";
}

StoppingModel RampStopping(double t_stop) {
  StoppingModel s;
  s.time_s.fill(t_stop);
  s.distance_per_speed_s.fill(t_stop / 2);
  return s;
}

StoppingModel FitStopping(const std::vector<StopMeasurement>& rows, const std::string& source) {
  StoppingModel s;
  std::array<bool, kNumPayloads> seen{};
  for (const StopMeasurement& r : rows) {
    const int i = PayloadIndex(r.payload);
    seen[i] = true;
    s.time_s[i] = std::max(s.time_s[i], r.stop_time_s);
    s.distance_per_speed_s[i] = std::max(s.distance_per_speed_s[i], r.stop_ratio_s);
  }
  for (Payload p : kPayloads) {
    if (!seen[PayloadIndex(p)]) {
      throw ConfigError(source + ": no stop measured with payload '" + PayloadName(p) +
                        "' (the table needs every payload: none, piece, box, crate)");
    }
  }
  return s;
}

std::string StoppingCsv(const std::vector<StopMeasurement>& rows) {
  std::ostringstream out;
  for (int c = 0; c < kNumColumns; ++c) out << (c ? "," : "") << kColumns[c];
  out << "\n";
  for (const StopMeasurement& r : rows) {
    out << PayloadName(r.payload) << "," << Number(r.mass_kg) << "," << r.extension << "," << r.axis
        << "," << Number(r.speed_share) << "," << Number(r.t_stop_s) << "," << Number(r.tcp_speed)
        << "," << Number(r.worst_speed) << "," << Number(r.stop_time_s) << ","
        << Number(r.tcp_distance) << "," << Number(r.worst_distance) << "," << r.worst_point << ","
        << Number(r.stop_ratio_s) << "\n";
  }
  return out.str();
}

std::string StoppingMarkdown(const std::vector<StopMeasurement>& rows) {
  std::ostringstream out;
  out << "| payload | kg | extension | axis | speed | TCP m/s | stop s | TCP stop m | worst stop m "
         "| worst point | m per m/s |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StopMeasurement& r : rows) {
    char line[320];
    std::snprintf(line, sizeof(line),
                  "| %s | %.3g | %s | %s | %.0f%% | %.2f | %.3f | %.3f | %.3f | %s | %.3f |\n",
                  PayloadName(r.payload), r.mass_kg, r.extension.c_str(), r.axis.c_str(),
                  100 * r.speed_share, r.tcp_speed, r.stop_time_s, r.tcp_distance, r.worst_distance,
                  r.worst_point.c_str(), r.stop_ratio_s);
    out << line;
  }
  return out.str();
}

std::vector<StopMeasurement> ReadStoppingTable(const std::string& path) {
  std::string text;
  try {
    text = ReadFile(path, "stopping table");
  } catch (const std::exception& e) {
    throw ConfigError("ssm.stopping_table: " + std::string(e.what()));
  }
  std::vector<StopMeasurement> rows;
  int line_no = 0;
  std::array<int, kNumColumns> col;
  col.fill(-1);
  size_t columns = 0;
  auto fail = [&](const std::string& what) {
    throw ConfigError(path + ":" + std::to_string(line_no) + ": " + what);
  };
  // a cell as an error line echoes it: escaped (a NUL byte would cut the line) and at most 200
  // bytes, keeping its start and its end, so the rule after it is never lost
  auto echo = [](const std::string& cell) { return PrintableLine(cell, 200); };
  ForEachCsvLine(text, [&](int at, const std::vector<std::string>& cells) {
    line_no = at;
    if (columns == 0) {
      // the header: every column, any order
      for (size_t i = 0; i < cells.size(); ++i) {
        int k = 0;
        while (k < kNumColumns && cells[i] != kColumns[k]) ++k;
        if (k == kNumColumns) fail("unknown column '" + echo(cells[i]) + "'");
        if (col[k] >= 0) fail("column '" + cells[i] + "' given twice");
        col[k] = static_cast<int>(i);
      }
      for (int k = 0; k < kNumColumns; ++k) {
        if (col[k] < 0) {
          fail(std::string("missing column '") + kColumns[k] +
               "' (hrc_commission --csv writes the table)");
        }
      }
      columns = cells.size();
      return;
    }
    if (cells.size() != columns) {
      fail(std::to_string(cells.size()) + " values, the header names " + std::to_string(columns));
    }
    auto text_of = [&](int k) -> const std::string& { return cells[col[k]]; };
    auto number = [&](int k) {
      const std::string& c = text_of(k);
      const ColumnBound& b = *BoundOf(k);
      // appended piece by piece (GCC 12 reports a false -Wrestrict on the chain of +)
      std::string rule = "[";
      rule += Number(b.lo);
      rule += ", ";
      rule += Number(b.hi);
      rule += "]";
      if (*b.unit) rule.append(" ").append(b.unit);
      rule.append(" (").append(b.why).append(")");
      double v = 0;
      try {
        size_t used = 0;
        v = std::stod(c, &used);
        if (used != c.size()) v = NAN;
      } catch (...) {
        v = NAN;
      }
      if (!std::isfinite(v)) {
        fail("column '" + std::string(kColumns[k]) + "': '" + echo(c) +
             "' is not a number (expected one in " + rule + ")");
      }
      if (v < b.lo || v > b.hi) {
        fail("column '" + std::string(kColumns[k]) + "': " + echo(c) + " is not in " + rule);
      }
      return v;
    };
    StopMeasurement r;
    bool known = false;
    for (Payload p : kPayloads) {
      if (text_of(0) == PayloadName(p)) r.payload = p, known = true;
    }
    if (!known) {
      fail("unknown payload '" + echo(text_of(0)) + "' (one of: none, piece, box, crate)");
    }
    r.mass_kg = number(1);
    r.extension = text_of(2);
    r.axis = text_of(3);
    r.speed_share = number(4);
    r.t_stop_s = number(5);
    r.tcp_speed = number(6);
    r.worst_speed = number(7);
    r.stop_time_s = number(8);
    r.tcp_distance = number(9);
    r.worst_distance = number(10);
    r.worst_point = text_of(11);
    r.stop_ratio_s = number(12);
    rows.push_back(r);
  });
  if (columns == 0) throw ConfigError(path + ": empty stopping table (no header)");
  if (rows.empty()) throw ConfigError(path + ": no rows after the header");
  return rows;
}

}  // namespace hrc
