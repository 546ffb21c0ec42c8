#include "hrc/twin/human_trace.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/base/text.h"
#include "hrc/twin/cell.h"

namespace hrc {
namespace {

// the latest time a row may have (s): the longest episode the config allows (env.time_limit_min
// at most 600 min); a later row is never replayed
constexpr double kMaxTraceTime = 36000;
// the fastest a human may move between two rows (m/s): faster than any human has run (the
// sprint record peaks near 12.4 m/s); a faster pair is a tracker's glitch, not a human
constexpr double kMaxTraceSpeed = 12.5;

// a cell as an error line echoes it: escaped (a NUL byte would cut the line) and bounded
std::string Echo(const std::string& cell) { return PrintableLine(cell, 200); }

int NearestZone(const CellLayout& layout, const Point2& p, double* distance) {
  int best = 0;
  double best_d = 1e18;
  for (int z = 0; z < static_cast<int>(layout.zone.size()); ++z) {
    const double d = std::hypot(layout.zone[z][0] - p[0], layout.zone[z][1] - p[1]);
    if (d < best_d) best = z, best_d = d;
  }
  *distance = best_d;
  return best;
}

}  // namespace

std::shared_ptr<const HumanTrace> HumanTrace::Load(const std::string& path,
                                                   const CellLayout& layout, const Cell& cell) {
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::exception& e) {
    throw ConfigError("human.trace: " + std::string(e.what()));
  }
  auto trace = std::make_shared<HumanTrace>();
  trace->path_ = path;
  int line_no = 0, col_t = -1, col_x = -1, col_y = -1, col_task = -1;
  size_t columns = 0;
  auto fail = [&](const std::string& what) {
    throw ConfigError(path + ":" + std::to_string(line_no) + ": " + what);
  };
  ForEachCsvLine(text, [&](int at, const std::vector<std::string>& cells) {
    line_no = at;
    if (columns == 0) {
      // the header
      for (size_t i = 0; i < cells.size(); ++i) {
        int* col = cells[i] == "t"      ? &col_t
                   : cells[i] == "x"    ? &col_x
                   : cells[i] == "y"    ? &col_y
                   : cells[i] == "task" ? &col_task
                                        : nullptr;
        if (!col) {
          fail("unknown column '" + Echo(cells[i]) + "' (expected t, x, y and optionally task)");
        }
        if (*col >= 0) fail("column '" + cells[i] + "' given twice");
        *col = static_cast<int>(i);
      }
      for (auto [col, name] : {std::pair{col_t, "t"}, {col_x, "x"}, {col_y, "y"}}) {
        if (col < 0) fail(std::string("missing column '") + name + "' (the header names t, x, y)");
      }
      columns = cells.size();
      return;
    }
    if (cells.size() != columns) {
      fail(std::to_string(cells.size()) + " values, the header names " + std::to_string(columns));
    }
    auto number = [&](int col, const char* name) {
      const std::string& c = cells[col];
      try {
        size_t used = 0;
        const double v = std::stod(c, &used);
        if (used == c.size() && std::isfinite(v)) return v;
      } catch (...) {
      }
      fail(std::string(name) + " is not a finite number ('" + Echo(c) + "')");
      return 0.0;
    };
    const double t = number(col_t, "t"), x = number(col_x, "x"), y = number(col_y, "y");
    if (t < 0) fail("t " + Echo(cells[col_t]) + " is negative (seconds from the episode's start)");
    if (t > kMaxTraceTime) {
      std::ostringstream m;
      m << "t " << t << " is not in [0, " << kMaxTraceTime
        << "] s (after the longest episode, env.time_limit_min at most 600)";
      fail(m.str());
    }
    if (!trace->t_.empty() && !(t > trace->t_.back())) {
      std::ostringstream m;
      m << "t " << t << " is not after the previous row's " << trace->t_.back();
      fail(m.str());
    }
    if (x < layout.floor_min[0] || x > layout.floor_max[0] || y < layout.floor_min[1] ||
        y > layout.floor_max[1]) {
      std::ostringstream m;
      m << "position (" << x << ", " << y << ") is outside the floor [" << layout.floor_min[0]
        << ", " << layout.floor_max[0] << "] x [" << layout.floor_min[1] << ", "
        << layout.floor_max[1] << "]";
      fail(m.str());
    }
    if (!trace->t_.empty()) {
      const Point2& a = trace->p_.back();
      const double speed = std::hypot(x - a[0], y - a[1]) / (t - trace->t_.back());
      if (!(speed <= kMaxTraceSpeed)) {
        std::ostringstream m;
        m << "the human moves at " << speed << " m/s from the previous row's (" << a[0] << ", "
          << a[1] << "); not in [0, " << kMaxTraceSpeed << "] m/s (faster than any human has run)";
        fail(m.str());
      }
    }
    int task = cell.idle_task();
    if (col_task >= 0 && !cells[col_task].empty()) {
      task = cell.TaskIndex(cells[col_task]);
      if (task < 0) {
        std::string names;
        for (int k = 0; k < cell.num_tasks(); ++k) {
          names += (k ? ", " : "") + std::string(cell.TaskName(k));
        }
        fail("unknown task '" + Echo(cells[col_task]) + "' (one of: " + names + ", or empty)");
      }
    }
    trace->t_.push_back(t);
    trace->p_.push_back({x, y});
    trace->task_.push_back(task);
  });
  if (columns == 0) throw ConfigError(path + ": empty trace (no header)");
  if (trace->t_.empty()) throw ConfigError(path + ": no rows after the header");
  // per point, from the end: the zone of the next stop and when the label's run ends
  const size_t n = trace->t_.size();
  trace->next_zone_.assign(n, cell.start_zone());
  trace->task_end_.assign(n, trace->t_.back());
  double d = 0;
  trace->next_zone_[n - 1] = NearestZone(layout, trace->p_[n - 1], &d);
  // a row is a stop if the human stands on either side of it (arriving, working, leaving)
  auto still = [&](size_t i) {  // segment (i, i + 1]
    const Point2 &a = trace->p_[i], &b = trace->p_[i + 1];
    return std::hypot(b[0] - a[0], b[1] - a[1]) < kStandSpeed * (trace->t_[i + 1] - trace->t_[i]);
  };
  for (size_t i = n - 1; i-- > 0;) {
    const bool stop = still(i) || (i > 0 && still(i - 1));
    const int zone = NearestZone(layout, trace->p_[i], &d);
    trace->next_zone_[i] = stop && d <= HumanTrace::kZoneRadius ? zone : trace->next_zone_[i + 1];
    trace->task_end_[i] =
        trace->task_[i] == trace->task_[i + 1] ? trace->task_end_[i + 1] : trace->t_[i + 1];
  }
  return trace;
}

TraceSample HumanTrace::At(double t, long* cursor) const {
  // the segment (t[i-1], t[i]] that holds t: a recorded row is where the human is at the end of
  // the tick that reached its time, so a time on a row gives that row (times match within
  // kTimeSlack: ticks accumulate rounding)
  constexpr double kTimeSlack = 1e-7;
  const long n = static_cast<long>(t_.size());
  long i = std::clamp(*cursor, 0L, n - 1);
  if (i > 0 && t <= t_[i - 1] + kTimeSlack) i = 0;  // time went back (a new episode)
  while (i < n && t_[i] < t - kTimeSlack) ++i;
  *cursor = std::min(i, n - 1);
  TraceSample s;
  if (i >= n || i == 0) {
    // before the first row or after the last: standing at that row
    const long k = i >= n ? n - 1 : 0;
    s.position = p_[k];
    s.task = task_[k];
    s.next_zone = next_zone_[k];
    s.task_left_s = std::max(0.0, task_end_[k] - t);
    return s;
  }
  s.task = task_[i];
  s.next_zone = next_zone_[i];
  s.task_left_s = std::max(0.0, task_end_[i] - t);
  const double dt = t_[i] - t_[i - 1], u = std::clamp((t - t_[i - 1]) / dt, 0.0, 1.0);
  const Point2 &a = p_[i - 1], &b = p_[i];
  s.position = {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])};
  s.velocity = {(b[0] - a[0]) / dt, (b[1] - a[1]) / dt};
  s.walking = std::hypot(s.velocity[0], s.velocity[1]) >= kStandSpeed;
  // on a row the human walks only if it moves on both sides: a row that ends a walk is an
  // arrival, one that starts a walk still a stop (as the FSM's own ticks are)
  if (s.walking && std::abs(t - t_[i]) <= kTimeSlack) {
    const bool moves_on = i + 1 < n && std::hypot(p_[i + 1][0] - b[0], p_[i + 1][1] - b[1]) >=
                                           kStandSpeed * (t_[i + 1] - t_[i]);
    if (!moves_on) s.walking = false, s.velocity = {0, 0};
  }
  return s;
}

}  // namespace hrc
