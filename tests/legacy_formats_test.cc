// The one versioning scheme of the byte formats (hrc/base/formats.h, byte_io.h): every format
// refuses a future tag or version with a message naming the format, what it found and what this
// build reads, and every legacy reader still reads bytes of its old layout, built here by hand
// from the layout the reader documents. (The committed fixtures: tests/data/checkpoint_v1.pt,
// PpoTest.CommittedVersionOneCheckpointStillEvaluates; tests/data/resume_v3_raw_env, a checkpoint
// with environment state tag v2, twin state tag v1 and run state tag v2 of a build of the compiled
// palletizing cell, whose resume is now refused:
// AppsTest.TrainRefusesACheckpointOfThePreviousEncoding.)
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "hrc/base/byte_io.h"
#include "hrc/base/formats.h"
#include "hrc/env/env.h"
#include "hrc/learner/ppo.h"
#include "hrc/twin/twin.h"
#include "hrc/twin/twin_state.h"
#include "test_util.h"

namespace hrc {
namespace {

// the message of the std::invalid_argument that `f` throws (fails the test if none)
template <typename F>
std::string Refusal(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument thrown";
  return "";
}

// `bytes` with the uint32 at `at` replaced by `value`
std::string WithUint32(std::string bytes, size_t at, uint32_t value) {
  std::memcpy(bytes.data() + at, &value, sizeof(value));
  return bytes;
}

// `bytes` with the uint64 at `at` replaced by `value`
std::string WithUint64(std::string bytes, size_t at, uint64_t value) {
  std::memcpy(bytes.data() + at, &value, sizeof(value));
  return bytes;
}

TEST(ByteIoFormatTest, RefusalsNameTheFormatWhatWasFoundAndWhatThisBuildReads) {
  static constexpr LegacyLayout legacy[] = {{0x5445535446543031ULL, "r1", "ReadOld"}};
  static constexpr ByteFormat format{"test format", 0x5445535446543032ULL, 3, 2, legacy, 1};
  ByteWriter w;
  PutFormatHeader(format, &w);
  ByteReader ok(w.bytes(), "test format");
  EXPECT_EQ(GetFormatTag(format, &ok), -1);
  EXPECT_EQ(GetFormatVersion(format, &ok), 3u);
  EXPECT_TRUE(ok.done());
  // a legacy tag: its index
  ByteWriter old;
  old.Put<uint64_t>(legacy[0].tag);
  ByteReader r_old(old.bytes(), "test format");
  EXPECT_EQ(GetFormatTag(format, &r_old), 0);
  // a future version, an older one than this build reads, an unknown tag
  const std::string future = WithUint32(w.bytes(), 8, 4);
  ByteReader r_future(future, "file.bin: test format");
  GetFormatTag(format, &r_future);
  EXPECT_EQ(Refusal([&] { GetFormatVersion(format, &r_future); }),
            "file.bin: test format tag TESTFT02 version 4 is not a format this build reads "
            "(newer, or not HRC Twin's); it reads tag TESTFT02 versions 2 to 3, tag TESTFT01");
  const std::string too_old = WithUint32(w.bytes(), 8, 1);
  ByteReader r_too_old(too_old, "test format");
  GetFormatTag(format, &r_too_old);
  EXPECT_NE(Refusal([&] { GetFormatVersion(format, &r_too_old); }).find("version 1 is not"),
            std::string::npos);
  const std::string unknown = WithUint64(w.bytes(), 0, 0x5445535446543033ULL);
  ByteReader r_unknown(unknown, "test format");
  EXPECT_EQ(Refusal([&] { GetFormatTag(format, &r_unknown); }),
            "test format tag TESTFT03 is not a format this build reads (newer, or not HRC "
            "Twin's); it reads tag TESTFT02 versions 2 to 3, tag TESTFT01");
  // a tag that is not text is shown in hex
  EXPECT_EQ(TagName(0x48524354574e0002ULL), "0x48524354574e0002");
}

TEST(ByteIoFormatTest, TheRunStateTableRefusesAFutureTagAndVersion) {
  // the run state's reader is private to train.cc; it reads its header through this table entry
  ByteWriter w;
  w.Put<uint64_t>(0x48524352554e3034ULL);  // "HRCRUN04"
  ByteReader r(w.bytes(), "run state");
  EXPECT_EQ(Refusal([&] { GetFormatTag(formats::kRunState, &r); }),
            "run state tag HRCRUN04 is not a format this build reads (newer, or not HRC Twin's); "
            "it reads tag HRCRUN03 version 1, tag HRCRUN01, tag HRCRUN02");
  EXPECT_NE(Refusal([&] {
              CheckFormatVersion(formats::kRunState, 2, "run state");
            }).find("run state tag HRCRUN03 version 2 is not"),
            std::string::npos);
  for (uint64_t tag : {0x48524352554e3031ULL, 0x48524352554e3032ULL, 0x48524352554e3033ULL}) {
    ByteWriter t;
    t.Put(tag);
    ByteReader rt(t.bytes(), "run state");
    EXPECT_NO_THROW(GetFormatTag(formats::kRunState, &rt));
  }
}

class TwinStateLegacyTest : public hrc_test::MujocoTest {};

TEST_F(TwinStateLegacyTest, RefusesAFutureVersionAndTag) {
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  a.Reset(4);
  ByteWriter w;
  PutTwinState(a.Snapshot(), &w);
  const std::string future = WithUint32(w.bytes(), 8, 5);
  ByteReader r(future, "twin state");
  EXPECT_EQ(Refusal([&] { GetTwinState(a.model(), &r); }),
            "twin state tag 0x48524354574e0002 version 5 is not a format this build reads "
            "(newer, or not HRC Twin's); it reads tag 0x48524354574e0002 versions 3 to 4, tag "
            "0x48524354574e0001");
  // field versions 1 and 2 held the compiled palletizing cell's layout: refused, not misread
  for (uint32_t old : {1u, 2u}) {
    const std::string bytes = WithUint32(w.bytes(), 8, old);
    ByteReader ro(bytes, "twin state");
    EXPECT_EQ(Refusal([&] { GetTwinState(a.model(), &ro); }),
              "twin state tag 0x48524354574e0002 version " + std::to_string(old) +
                  " is not a format this build reads (newer, or not HRC Twin's); it reads tag "
                  "0x48524354574e0002 versions 3 to 4, tag 0x48524354574e0001");
  }
  const std::string tag = WithUint64(w.bytes(), 0, 0x48524354574e0003ULL);
  ByteReader rt(tag, "twin state");
  EXPECT_NE(Refusal([&] { GetTwinState(a.model(), &rt); }).find("tag 0x48524354574e0003 is not"),
            std::string::npos);
}

TEST_F(TwinStateLegacyTest, FieldVersion3HoldsNoDuringStepsAndReadsWithNone) {
  // version 4 added the human's steps of a task whose effects run during its work: version 3
  // bytes of the same state read back with none, every other field the same
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  a.Reset(4);
  TwinLogic logic = a.Snapshot().logic;
  logic.human.num_during = 1;
  logic.human.during[0] = {3, 1, 12, 5};
  ByteWriter v3, v4;
  FieldWriter(&v3, 3)(logic);
  FieldWriter(&v4, 4)(logic);
  EXPECT_LT(v3.bytes().size(), v4.bytes().size());
  TwinLogic back;
  ByteReader r(v3.bytes(), "twin state");
  FieldReader(&r, 3)(back);
  EXPECT_EQ(back.human.num_during, 0);
  back.human.num_during = 1;
  back.human.during[0] = {3, 1, 12, 5};
  ByteWriter again;
  FieldWriter(&again, 4)(back);
  EXPECT_EQ(again.bytes(), v4.bytes());
}

// the logic's bytes under today's field list, to compare two logics exactly
std::string LogicBytes(const TwinLogic& logic) {
  ByteWriter w;
  FieldWriter(&w, formats::kTwinState.version)(logic);
  return w.bytes();
}

TEST_F(TwinStateLegacyTest, ReadsTagV1) {
  Twin a(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  a.Reset(4);
  hrc_test::RunTicks(&a, 333, 1);
  const TwinState state = a.Snapshot();
  const TwinLogic& s = state.logic;
  // tag v1 (ReadTwinLogicV1): the tag, the size of TwinLogic, its members as memory, mjData
  ByteWriter w;
  w.Put<uint64_t>(formats::kTwinStateLegacy[0].tag);
  w.Put<uint64_t>(TwinLogicV1Size());
  w.Put(s.conditions);
  w.Put(s.process);
  w.Put(s.human);
  w.Put(s.time);
  w.Put(s.override);
  w.Put(s.separation);
  w.Put(s.busy);
  w.Put(s.fault);
  w.Put(s.plan.action);
  w.Put(s.plan.duration);
  w.PutVector(s.plan.segments);
  w.Put(s.seg);
  w.Put(s.seg_t);
  w.Put(s.q_ref);
  w.Put(s.qd_ref);
  w.Put(s.payload);
  w.Put(s.mounted_tool);
  w.Put(s.counters);
  const std::string physics = state.physics.ToBytes();
  w.PutVector(std::vector<char>(physics.begin(), physics.end()));
  ByteReader r(w.bytes(), "twin state");
  const TwinState read = GetTwinState(a.model(), &r);
  EXPECT_TRUE(r.done());
  // the members v1 held, and the defaults of those field version 2 added
  TwinLogic want = s;
  want.stop_requested = false;
  want.approach_speed = 0;
  want.protective_distance = 0;
  EXPECT_EQ(LogicBytes(read.logic), LogicBytes(want));
  EXPECT_EQ(read.physics.ToBytes(), physics);
  // a v1 writer of another memory layout is refused
  const std::string other = WithUint64(w.bytes(), 8, TwinLogicV1Size() + 8);
  ByteReader ro(other, "twin state");
  EXPECT_THROW(GetTwinState(a.model(), &ro), std::invalid_argument);
}

class EnvStateLegacyTest : public hrc_test::MujocoTest {
 protected:
  // an environment a few decisions into an episode
  static EnvState Stepped(Env* env) {
    env->Reset(7);
    for (int k = 0; k < 3; ++k) {
      const ActionMask mask = env->action_mask();
      int a = 0;
      while (a + 1 < kNumActions && (!mask[a] || a == kWait)) ++a;
      env->Step(a);
    }
    return env->Snapshot();
  }
};

TEST_F(EnvStateLegacyTest, RefusesAFutureVersionAndTag) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  const std::string bytes = EnvStateToBytes(Stepped(&env));
  const std::string future = WithUint32(bytes, 8, 4);
  const std::string m = Refusal([&] { EnvStateFromBytes(env.twin().model(), future); });
  EXPECT_EQ(m,
            "environment state tag 0x4852434556530003 version 4 is not a format this build reads "
            "(newer, or not HRC Twin's); it reads tag 0x4852434556530003 versions 1 to 3, tag "
            "0x4852434556530002");
  const std::string tag = WithUint64(bytes, 0, 0x4852434556530004ULL);
  EXPECT_NE(Refusal([&] {
              EnvStateFromBytes(env.twin().model(), tag);
            }).find("environment state tag 0x4852434556530004 is not"),
            std::string::npos);
  // today's bytes survive a round trip byte for byte
  EXPECT_EQ(EnvStateToBytes(EnvStateFromBytes(env.twin().model(), bytes)), bytes);
}

// PerceptionState as environment state tag v2 laid it out in memory (ReadEnvLogicV2)
struct PerceptionStateV2 {
  TrackerState tracker;
  struct {
    ZoneBelief belief;
    int standing_zone, left_zone;
    double standing_s, t;
  } intent;
  bool fresh;
};

TEST_F(EnvStateLegacyTest, ReadsTagV2) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(),
          hrc_test::MakeConfig({"perception.mode=tracked"}));
  const EnvState state = Stepped(&env);
  const EnvLogic& s = state.logic;
  // tag v2: the tag, the twin state, EnvLogic's members as memory
  ByteWriter w;
  w.Put<uint64_t>(formats::kEnvStateLegacy[0].tag);
  PutTwinState(state.twin, &w);
  PerceptionStateV2 p;
  std::memset(static_cast<void*>(&p), 0, sizeof(p));
  p.tracker = s.perception.tracker;
  p.intent.belief = s.perception.intent.belief;
  p.intent.standing_zone = s.perception.intent.standing_zone;
  p.intent.left_zone = s.perception.intent.left_zone;
  p.intent.standing_s = s.perception.intent.standing_s;
  p.intent.t = s.perception.intent.t;
  p.fresh = s.perception.fresh;
  w.Put(p);
  w.Put(s.stats);
  w.Put(s.last_action);
  w.Put(s.last_duration);
  w.Put(s.idle_since);
  w.Put(s.done);
  const EnvState read = EnvStateFromBytes(env.twin().model(), w.bytes());
  // the members v2 held, and the defaults of the rest
  EnvLogic want;
  want.perception.tracker = s.perception.tracker;
  want.perception.intent.belief = s.perception.intent.belief;
  want.perception.intent.standing_zone = s.perception.intent.standing_zone;
  want.perception.intent.left_zone = s.perception.intent.left_zone;
  want.perception.intent.standing_s = s.perception.intent.standing_s;
  want.perception.intent.t = s.perception.intent.t;
  want.perception.fresh = s.perception.fresh;
  want.stats = s.stats;
  want.last_action = s.last_action;
  want.last_duration = s.last_duration;
  want.idle_since = s.idle_since;
  want.done = s.done;
  auto logic_bytes = [](const EnvLogic& l) {
    ByteWriter b;
    FieldWriter(&b, formats::kEnvState.version)(l);
    return b.bytes();
  };
  EXPECT_EQ(logic_bytes(read.logic), logic_bytes(want));
  ByteWriter twin;
  PutTwinState(state.twin, &twin);
  ByteWriter twin_read;
  PutTwinState(read.twin, &twin_read);
  EXPECT_EQ(twin_read.bytes(), twin.bytes());
}

TEST(CheckpointFormatTest, RefusesAFutureVersionNamingTagAndVersions) {
  // a committed checkpoint with its envelope's version patched to 4 (the version tensor's int64
  // follows the tag's in the archive's storage)
  std::ifstream in(HRC_SOURCE_DIR "/docs/runs/greedy/checkpoint.pt", std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string bytes = ss.str();
  const int64_t format[2] = {static_cast<int64_t>(formats::kCheckpoint.tag), 3};
  std::string pattern(reinterpret_cast<const char*>(format), sizeof(format));
  const size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  bytes = WithUint64(bytes, at + 8, 4);
  const std::string file = testing::TempDir() + "/legacy_formats_future.pt";
  std::ofstream(file, std::ios::binary) << bytes;
  std::string m;
  try {
    TrainedPolicyFactory(file);
  } catch (const CheckpointError& e) {
    m = e.what();
  }
  EXPECT_EQ(m, file +
                   ": checkpoint tag HRCtPTK1 version 4 is not a format this build reads (newer, "
                   "or not HRC Twin's); it reads tag HRCtPTK1 versions 2 to 3, and version 1 (no "
                   "envelope)");
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace hrc
