// The table of every byte format HRC Twin writes: its tag, its field-list versions and the older
// layouts this build still reads, each with the revision that wrote it and its legacy reader. One
// versioning scheme (byte_io.h: PutFormatHeader, GetFormatTag, GetFormatVersion, FormatRefusal)
// reads and refuses all of them. The legacy readers, one source file per floor:
// src/twin/legacy_formats.cc (twin state), src/env/legacy_formats.cc (environment state and the
// run state's episode window), and the two checkpoint layouts in src/learner/checkpoint.cc
// (OpenCheckpoint, PpoTrainer::Load), which read torch archives rather than bytes.
//
// Changing a writer means a new field-list version (or, for a new encoding, a new tag whose
// predecessor gets a legacy reader): today's bytes stay readable, and the committed checkpoints
// in docs/runs/ load and re-save byte for byte.
#ifndef HRC_BASE_FORMATS_H_
#define HRC_BASE_FORMATS_H_

#include <cstdint>

#include "hrc/base/byte_io.h"

namespace hrc {
namespace formats {

// Twin state (src/twin/twin_state.cc): tag, field-list version, TwinLogic's fields, mjData's
// bytes. Field version 1: df5f11d (the field encoding); 2: 92ce2b5 (TwinLogic's stop request,
// approach speed and S_p); 3: the line state as the cell description's variables (issue 38: the
// crates' whereabouts among them, the human's arrays sized by the cell's bounds, a segment's
// variant and visit in place of its event); 4: the human's steps of a task whose effects run
// during its work (EffectTiming::kDuring; none in version 3 bytes). Versions 1 and 2 are
// refused: they are the compiled palletizing cell's layout, and a state is only resumed by the
// build that wrote it.
inline constexpr LegacyLayout kTwinStateLegacy[] = {
    {0x48524354574e0001ULL, "b05eb74 (TwinLogic's members as that build's memory)",
     "ReadTwinLogicV1"},
};
inline constexpr ByteFormat kTwinState{
    "twin state", 0x48524354574e0002ULL, 4, 3, kTwinStateLegacy, 1};

// Environment state (src/env/env.cc): tag, field-list version, the twin state, EnvLogic's fields.
// Field version 1: df5f11d (the field encoding); 2: 5b096d8 (the calibration record); 3: bc04d19
// (the goal filter's remembered stays and the curriculum's truth flag).
inline constexpr LegacyLayout kEnvStateLegacy[] = {
    {0x4852434556530002ULL, "d9e08bf (with perception; EnvLogic's members as that build's memory)",
     "ReadEnvLogicV2"},
};
inline constexpr ByteFormat kEnvState{
    "environment state", 0x4852434556530003ULL, 3, 1, kEnvStateLegacy, 1};

// Run state (src/learner/train.cc): tag "HRCRUN03", the config, envs, seed, metrics.csv, then
// the field-list version of the episode window (1: 3bca6ad), the window field by field, and the
// world size. The legacy tags held the window as that build's memory (ReadEpisodeWindowRaw).
inline constexpr LegacyLayout kRunStateLegacy[] = {
    {0x48524352554e3031ULL, "814bfff (one process, no world size)", "ReadEpisodeWindowRaw"},
    {0x48524352554e3032ULL, "6f6735c (with the world size)", "ReadEpisodeWindowRaw"},
};
inline constexpr ByteFormat kRunState{"run state", 0x48524352554e3033ULL, 1, 1, kRunStateLegacy, 2};
// the indices of the run state's legacy layouts
inline constexpr int kRunStateV1 = 0, kRunStateV2 = 1;

// Checkpoint (src/learner/checkpoint.cc): a torch archive whose "format" tensor holds the
// envelope's tag "HRCtPTK1" and the version, 2 (814bfff: the envelope with its checksum and the
// run state; evaluates, never resumes) or 3 (31b514d: the flat Adam state and one sampling stream
// per environment). Version 1 (before 814bfff) is the learner's archive without an envelope; it
// has no tag, so it is no legacy tag here: OpenCheckpoint reads a file without "format" as it.
inline constexpr ByteFormat kCheckpoint{"checkpoint", 0x4852437450544b31ULL, 3, 2, nullptr, 0};
// the version of the checkpoints without an envelope
inline constexpr int64_t kCheckpointUnenveloped = 1;

}  // namespace formats
}  // namespace hrc

#endif  // HRC_BASE_FORMATS_H_
