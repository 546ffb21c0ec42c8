// The twin's legacy byte layouts (the table: hrc/base/formats.h): the readers of the twin state
// tags that older revisions wrote and this build still reads.
#include <array>

#include "hrc/base/byte_io.h"
#include "hrc/twin/twin_state.h"

namespace hrc {
namespace {

// TwinLogic as twin state tag v1 knew it (b05eb74, before field format 2's members): its size
// tells a v1 writer of this layout
struct TwinLogicV1 {
  TwinConditions conditions;
  ProcessState process;
  HumanState human;
  double time, override, separation;
  bool busy, fault;
  MotionPlan plan;
  int seg;
  double seg_t;
  JointVector q_ref, qd_ref;
  Payload payload;
  int mounted_tool;
  TwinCounters counters;
};

}  // namespace

size_t TwinLogicV1Size() { return sizeof(TwinLogicV1); }

TwinLogic ReadTwinLogicV1(ByteReader* r) {
  if (r->Get<uint64_t>() != sizeof(TwinLogicV1)) r->Fail();
  TwinLogic s;
  s.conditions = r->Get<TwinConditions>();
  s.process = r->Get<ProcessState>();
  s.human = r->Get<HumanState>();
  s.time = r->Get<double>();
  s.override = r->Get<double>();
  s.separation = r->Get<double>();
  s.busy = r->Get<bool>();
  s.fault = r->Get<bool>();
  s.plan.action = r->Get<int>();
  s.plan.duration = r->Get<double>();
  s.plan.segments = r->GetVector<Segment>();
  s.seg = r->Get<int>();
  s.seg_t = r->Get<double>();
  s.q_ref = r->Get<JointVector>();
  s.qd_ref = r->Get<JointVector>();
  s.payload = r->Get<Payload>();
  s.mounted_tool = r->Get<int>();
  s.counters = r->Get<TwinCounters>();
  return s;
}

}  // namespace hrc
