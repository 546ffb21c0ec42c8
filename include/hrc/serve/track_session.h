// The cell sessions of hrc_serve in tracked mode: per cell controller a tracker that receives a
// real tracker's measurements and the goal-inference filter, advanced by POST /v1/track and read
// by POST /v1/act (docs/serving.md). The same tracker and filter code as the twin's
// tracked perception, fed the same ticks, so a remote decision sees the floats a local one does.
#ifndef HRC_SERVE_TRACK_SESSION_H_
#define HRC_SERVE_TRACK_SESSION_H_

#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/env/env.h"
#include "hrc/perception/intent.h"
#include "hrc/perception/tracker.h"
#include "hrc/serve/cell_state.h"
#include "hrc/twin/layout.h"
#include "hrc/twin/process.h"

namespace hrc {

// Everything that determines a session's future (a value).
struct TrackSessionState {
  TrackerState tracker;
  IntentState intent;
  ProcessState line;   // the line state of the latest tick that sent one
  double t = 0;        // the time of the latest tick (the cell's clock, s)
  bool fresh = false;  // a measurement arrived at the latest tick
  long ticks = 0;      // ticks since the start
};

// One tick of a POST /v1/track body: the measurements that arrived at time `t`, oldest first,
// and the line state if it changed (else the session's stays).
struct TrackTick {
  double t = 0;
  std::vector<Measurement> arrived;
  std::optional<ProcessState> line;
};

// A parsed POST /v1/track body.
struct TrackRequest {
  std::string session;
  // (re)starts the session: the human is at `position` at time `t` in line state `line`
  struct Start {
    double t = 0;
    Point2 position{};
    ProcessState line;
  };
  std::optional<Start> start;
  std::vector<TrackTick> ticks;
  bool end = false;  // forget the session after this request
};

// The longest session name, in bytes.
inline constexpr size_t kMaxSessionNameLength = 64;
// The largest |coordinate| (m) and |time| (s) a track request may hold: a cell is metres
// across, a clock runs for years; beyond these the filter's arithmetic would overflow.
inline constexpr double kMaxTrackCoordinate = 1e3;
inline constexpr double kMaxTrackTime = 1e9;

// Returns the request of the body `body` (line states with `process`'s capacities). Throws
// RequestError (400/422) naming the field and the rule.
TrackRequest TrackRequestFromJson(const nlohmann::json& body, const Process& process);

// Returns the ticks `log.ticks[first, first + count)` as a POST /v1/track "ticks" list; a tick
// carries its line only if it differs from the last one sent: `*last_line` (updated), or with
// `last_line` null the first tick's and then each change.
nlohmann::json TrackTicksToJson(const PerceptionLog& log, int first, int count,
                                const Process& process, ProcessState* last_line);

// Returns the "start" object of an episode that `env` has just reset (tracked mode): the
// operator's known start, as the twin's tracker delivers it, and the line.
nlohmann::json TrackStartToJson(const Env& env);

// The sessions. Thread-safe: each request locks its session; requests of different sessions
// run at once.
class TrackSessions {
 public:
  // At most `max_sessions` at once; one unused for `ttl_s` (wall clock) is forgotten.
  TrackSessions(const Config& config, std::shared_ptr<const CellModel> cell, int max_sessions,
                double ttl_s);

  // Applies `request` at wall time `now` (s, steady clock): starts the session if asked, then
  // runs its ticks through the tracker and the filter, all or nothing. Returns the session's
  // estimate after them. Throws RequestError: 404 for an unknown or expired session without a
  // start, 422 for a tick before the session's time or a measurement out of time order, 429
  // when starting one more session than allowed.
  nlohmann::json Track(const TrackRequest& request, double now);

  // Returns what session `name` perceives of the human now in line state `line` (the decision's,
  // from its cell state). Throws RequestError 404 for an unknown or expired session.
  PerceivedHuman Perceive(const std::string& name, const ProcessState& line, double now);

  // Returns the number of live sessions.
  int size(double now);

 private:
  // Locks: `mutex` guards `state` and `forgotten`; the registry's `mutex_` guards the map and
  // `last_used`. A thread that holds both took `mutex` first.
  struct Session {
    std::mutex mutex;
    TrackSessionState state;
    bool forgotten = false;  // removed from the registry (a request holding it finds it anew)
    double last_used = 0;
  };
  std::shared_ptr<Session> Find(const std::string& name, double now, bool create);
  void Apply(const TrackRequest& request, TrackSessionState* s) const;
  // forgets `name` if it is still `session`; the caller holds session->mutex
  void Forget(const std::string& name, Session* session);

  Process process_;
  Tracker tracker_;
  IntentFilter filter_;
  int max_sessions_;
  double ttl_s_;
  // the largest step between two measurements dt apart: max_speed * dt + jump_m_
  double max_speed_, jump_m_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
};

}  // namespace hrc

#endif  // HRC_SERVE_TRACK_SESSION_H_
