// The twin's state as bytes: the physics state (mjData's buffer) and the logic, written field by
// field with a version, and the reader of the legacy format v1.
#include "hrc/twin/twin_state.h"

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/byte_io.h"

namespace hrc {
namespace {

// mjData's info header: the scalars before its buffer pointers (sizes, warnings, time, ...)
constexpr size_t kInfoHeader = offsetof(mjData, buffer);

}  // namespace

PhysicsState::PhysicsState(const PhysicsState& other) { *this = other; }

PhysicsState& PhysicsState::operator=(const PhysicsState& other) {
  if (this == &other) return *this;
  if (!other.data_) {
    mj_deleteData(data_);
    data_ = nullptr;
    model_ = nullptr;
  } else {
    Save(other.model_, other.data_);
  }
  return *this;
}

PhysicsState::PhysicsState(PhysicsState&& other) noexcept
    : model_(other.model_), data_(other.data_) {
  other.data_ = nullptr;
}

PhysicsState& PhysicsState::operator=(PhysicsState&& other) noexcept {
  std::swap(model_, other.model_);
  std::swap(data_, other.data_);
  return *this;
}

PhysicsState::~PhysicsState() { mj_deleteData(data_); }

void PhysicsState::Save(const mjModel* m, const mjData* d) {
  if (data_ && model_ != m) {
    mj_deleteData(data_);
    data_ = nullptr;
  }
  model_ = m;
  data_ = mj_copyData(data_, m, d);
}

void PhysicsState::Restore(const mjModel* m, mjData* d) const {
  if (!data_ || data_->nbuffer != d->nbuffer || data_->nstack != d->nstack) {
    throw std::invalid_argument("twin state: the physics state is empty or for another model");
  }
  mj_copyData(d, m, data_);
}

std::string PhysicsState::ToBytes() const {
  if (!data_) return std::string();
  std::string bytes(kInfoHeader + data_->nbuffer, '\0');
  std::memcpy(bytes.data(), data_, kInfoHeader);
  std::memcpy(bytes.data() + kInfoHeader, data_->buffer, data_->nbuffer);
  return bytes;
}

void PhysicsState::FromBytes(const mjModel* m, const std::string& bytes) {
  if (data_ && model_ != m) {
    mj_deleteData(data_);
    data_ = nullptr;
  }
  model_ = m;
  if (!data_) data_ = mj_makeData(m);
  const size_t need = kInfoHeader + data_->nbuffer;
  mjData header;
  if (bytes.size() == need) std::memcpy(&header, bytes.data(), kInfoHeader);
  if (bytes.size() != need || header.nbuffer != data_->nbuffer || header.nstack != data_->nstack) {
    throw std::invalid_argument("twin state: the physics state is for another model (" +
                                std::to_string(bytes.size()) + " bytes, this model needs " +
                                std::to_string(need) + ")");
  }
  // the info header holds no pointers; the buffer holds every array of mjData
  std::memcpy(data_, bytes.data(), kInfoHeader);
  std::memcpy(data_->buffer, bytes.data() + kInfoHeader, data_->nbuffer);
}

namespace {

// format tags: v1 wrote TwinLogic's members as this build's memory (read back by builds of the
// same layout only, checked by its size); v2 writes them field by field (byte_io.h)
constexpr uint64_t kTwinStateTagV1 = 0x48524354574e0001ULL;      // "HRCTWN" v1
constexpr uint64_t kTwinStateTagFields = 0x48524354574e0002ULL;  // "HRCTWN" v2
// of the field lists (byte_io.h): 2 adds TwinLogic's stop request, approach speed and S_p
constexpr uint32_t kTwinFieldsVersion = 2;

// TwinLogic as format v1 knew it (before field format 2's members): its size tells a v1 writer
// of this layout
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
  std::array<bool, 2> crate_away;
  TwinCounters counters;
};

// reads version 1 bytes: the members as this build lays them out in memory
TwinLogic GetLogicV1(ByteReader* r) {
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
  s.crate_away = r->Get<std::array<bool, 2>>();
  s.counters = r->Get<TwinCounters>();
  return s;
}

}  // namespace

void PutTwinState(const TwinState& state, ByteWriter* w) {
  w->Put(kTwinStateTagFields);
  w->Put(kTwinFieldsVersion);
  FieldWriter fields(w, kTwinFieldsVersion);
  fields(state.logic);
  const std::string physics = state.physics.ToBytes();
  w->PutVector(std::vector<char>(physics.begin(), physics.end()));
}

TwinState GetTwinState(const mjModel* m, ByteReader* r) {
  TwinState state;
  const uint64_t tag = r->Get<uint64_t>();
  if (tag == kTwinStateTagFields) {
    const uint32_t version = r->Get<uint32_t>();
    if (version < 1 || version > kTwinFieldsVersion) r->Fail();
    FieldReader fields(r, version);
    fields(state.logic);
  } else if (tag == kTwinStateTagV1 && r->Get<uint64_t>() == sizeof(TwinLogicV1)) {
    state.logic = GetLogicV1(r);
  } else {
    r->Fail();
  }
  const std::vector<char> physics = r->GetVector<char>();
  state.physics.FromBytes(m, std::string(physics.begin(), physics.end()));
  if (state.logic.busy && (state.logic.seg < 0 ||
                           state.logic.seg >= static_cast<int>(state.logic.plan.segments.size()))) {
    r->Fail();
  }
  return state;
}

}  // namespace hrc
