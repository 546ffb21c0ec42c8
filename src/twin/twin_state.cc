// The twin's state as bytes: the physics state (mjData's buffer) and the logic, written field by
// field under the twin state's tag and version (hrc/base/formats.h; its legacy reader is in
// legacy_formats.cc).
#include "hrc/twin/twin_state.h"

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/byte_io.h"
#include "hrc/base/formats.h"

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

void PutTwinState(const TwinState& state, ByteWriter* w) {
  PutFormatHeader(formats::kTwinState, w);
  FieldWriter fields(w, formats::kTwinState.version);
  fields(state.logic);
  const std::string physics = state.physics.ToBytes();
  w->PutVector(std::vector<char>(physics.begin(), physics.end()));
}

TwinState GetTwinState(const mjModel* m, ByteReader* r) {
  TwinState state;
  if (GetFormatTag(formats::kTwinState, r) < 0) {
    FieldReader fields(r, GetFormatVersion(formats::kTwinState, r));
    fields(state.logic);
  } else {
    state.logic = ReadTwinLogicV1(r);  // the one legacy tag (formats.h)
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
