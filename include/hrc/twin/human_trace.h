// A recorded human trajectory (human.source: trace): positions over time with optional task
// labels, replayed by the human in place of its FSM (docs/perception.md, "Recorded humans").
// Immutable.
#ifndef HRC_TWIN_HUMAN_TRACE_H_
#define HRC_TWIN_HUMAN_TRACE_H_

#include <memory>
#include <string>
#include <vector>

#include "hrc/twin/cell.h"
#include "hrc/twin/layout.h"

namespace hrc {

// Where the trace puts the human at one time.
struct TraceSample {
  Point2 position{}, velocity{};
  bool walking = false;
  int task = 0;            // the labelled task (the cell's idle task where unlabelled)
  int next_zone = 0;       // the zone of the human's next (or current) stop
  double task_left_s = 0;  // seconds until the label changes
};

class HumanTrace {
 public:
  // A human slower than this between two points stands.
  static constexpr double kStandSpeed = 0.05;  // m/s
  // A stop or a task's end within this of a zone's work point is at that zone.
  static constexpr double kZoneRadius = 0.5;  // m

  // Reads the CSV at `path`: a header naming the columns t, x, y and optionally task (any
  // order), then one row per measurement with t in seconds from the episode's start (in [0,
  // 36000], the longest episode; strictly increasing; before the first row the human stands at
  // its point), x and y in the world frame (m) on the floor of `layout` and at most 12.5 m/s from
  // the previous row's (faster than any human runs), and task empty or a task name of `cell`'s
  // task table (palletizing: "restock A", "close lid L", "bring box R", "desk work", ...). Throws
  // ConfigError naming the file, the line and the problem, with every cell it names escaped
  // (PrintableLine).
  static std::shared_ptr<const HumanTrace> Load(const std::string& path, const CellLayout& layout,
                                                const Cell& cell);

  // Returns the sample at time `t` (s); `cursor` (a point index, part of the human's state)
  // speeds up the search of times that only grow. Past the last point the human stands there.
  TraceSample At(double t, long* cursor) const;

  const std::string& path() const { return path_; }
  size_t size() const { return t_.size(); }
  double duration() const { return t_.back(); }

 private:
  std::string path_;
  std::vector<double> t_;
  std::vector<Point2> p_;
  std::vector<int> task_;
  std::vector<int> next_zone_;    // per point: the zone of the next stop at or after it
  std::vector<double> task_end_;  // per point: when its label's run ends
};

}  // namespace hrc

#endif  // HRC_TWIN_HUMAN_TRACE_H_
