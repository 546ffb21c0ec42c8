#include "hrc/render/timeline.h"

#include <cstdio>

namespace hrc {

void TimelineRecorder::Record(const Twin& twin) {
  int halts = twin.counters().halts;
  bool halted = !timeline_.samples.empty() && halts != timeline_.samples.back().halts;
  if (timeline_.samples.empty()) {
    timeline_.protective_distance = twin.ssm().ProtectiveDistance();
    timeline_.slow_distance = twin.ssm().SlowDistance();
    const Cell& cell = twin.process().cell();
    for (const ActionDef& a : cell.actions()) timeline_.actions.push_back(a.name);
    for (const TaskDef& t : cell.tasks()) timeline_.tasks.push_back(t.name);
  }
  if (twin.time() + 1e-9 < next_t_ && !halted) return;
  TimelineSample s;
  s.t = twin.time();
  s.action = twin.current_action();
  s.human_task = twin.human().task;
  s.human_walking = twin.human().walking;
  s.human_x = twin.human().position[0];
  s.human_y = twin.human().position[1];
  s.speed_override = twin.speed_override();
  s.separation = twin.separation();
  s.halts = halts;
  timeline_.samples.push_back(s);
  while (next_t_ <= twin.time() + 1e-9) next_t_ += interval_s_;
}

std::string TimelineCsv(const Timeline& timeline) {
  std::string out = "t_s,action,human_task,human_walking,speed_override,separation_m,halts\n";
  char line[256];
  for (const TimelineSample& s : timeline.samples) {
    std::snprintf(line, sizeof line, "%.3f,%s,%s,%d,%.4f,%.4f,%d\n", s.t,
                  timeline.ActionName(s.action), timeline.TaskName(s.human_task),
                  s.human_walking ? 1 : 0, s.speed_override, s.separation, s.halts);
    out += line;
  }
  return out;
}

std::string HumanTraceCsv(const Timeline& timeline) {
  std::string out = "t,x,y,task\n";
  char line[128];
  double last_t = -1;
  for (const TimelineSample& s : timeline.samples) {
    if (s.t <= last_t) continue;  // a halt may add a sample at a time already written
    last_t = s.t;
    std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f,%s\n", s.t, s.human_x, s.human_y,
                  timeline.TaskName(s.human_task));
    out += line;
  }
  return out;
}

}  // namespace hrc
