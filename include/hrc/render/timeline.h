// The per-time record of one episode: what the robot and the human did and what the SSM saw.
#ifndef HRC_RENDER_TIMELINE_H_
#define HRC_RENDER_TIMELINE_H_

#include <string>
#include <vector>

#include "hrc/twin/twin.h"

namespace hrc {

// One sample of the episode.
struct TimelineSample {
  double t = 0;        // simulated time, s
  int action = 0;      // robot action in progress (the cell's wait action when idle)
  int human_task = 0;  // a row of the cell's task table
  bool human_walking = false;
  double speed_override = 1;
  double separation = 0;            // m
  int halts = 0;                    // halts so far
  double human_x = 0, human_y = 0;  // m, world frame
};

// A whole episode's samples plus the SSM distances they are judged against.
struct Timeline {
  double protective_distance = 0;           // S_p, m
  double slow_distance = 0;                 // S_p + slow_margin, m
  std::vector<std::string> actions, tasks;  // the cell's action and task names (legends)
  std::vector<TimelineSample> samples;

  // Returns the name of action `a` / task `t` ("?" out of range).
  const char* ActionName(int a) const {
    return a >= 0 && a < static_cast<int>(actions.size()) ? actions[a].c_str() : "?";
  }
  const char* TaskName(int t) const {
    return t >= 0 && t < static_cast<int>(tasks.size()) ? tasks[t].c_str() : "?";
  }
};

// Samples a twin every `interval_s` of simulated time (and at every halt). Only reads the twin.
class TimelineRecorder {
 public:
  explicit TimelineRecorder(double interval_s = 0.1) : interval_s_(interval_s) {}
  // Records `twin` if a sample is due; call after every control tick.
  void Record(const Twin& twin);
  const Timeline& timeline() const { return timeline_; }

 private:
  double interval_s_;
  double next_t_ = 0;
  Timeline timeline_;
};

// Formats a timeline as CSV (one row per sample, action and task by name).
std::string TimelineCsv(const Timeline& timeline);

// Formats the human's part of `timeline` as a trace for human.source: trace (columns t, x, y,
// task; the format of docs/perception.md, "Recorded humans").
std::string HumanTraceCsv(const Timeline& timeline);

}  // namespace hrc

#endif  // HRC_RENDER_TIMELINE_H_
