// The environment floor's legacy byte layouts (the table: hrc/base/formats.h): the readers of the
// environment state and run state tags that older revisions wrote and this build still reads.
#include <vector>

#include "hrc/base/byte_io.h"
#include "hrc/env/env.h"

namespace hrc {
namespace {

// the memory layout of PerceptionState in the builds that wrote environment state tag v2
// (d9e08bf, before IntentState::seen)
struct PerceptionStateV2 {
  TrackerState tracker;
  struct {
    ZoneBelief belief;
    int standing_zone, left_zone;
    double standing_s, t;
  } intent;
  bool fresh;
};

}  // namespace

EnvLogic ReadEnvLogicV2(ByteReader* r) {
  EnvLogic s;
  const auto p = r->Get<PerceptionStateV2>();
  s.perception.tracker = p.tracker;
  s.perception.intent.belief = p.intent.belief;
  s.perception.intent.standing_zone = p.intent.standing_zone;
  s.perception.intent.left_zone = p.intent.left_zone;
  s.perception.intent.standing_s = p.intent.standing_s;
  s.perception.intent.t = p.intent.t;
  s.perception.fresh = p.fresh;
  s.stats = r->Get<EpisodeStats>();
  s.last_action = r->Get<int>();
  s.last_duration = r->Get<double>();
  s.idle_since = r->Get<double>();
  s.done = r->Get<bool>();
  return s;
}

std::vector<EpisodeStats> ReadEpisodeWindowRaw(ByteReader* r) {
  return r->GetVector<EpisodeStats>();
}

}  // namespace hrc
