#include "hrc/serve/track_session.h"

#include <cmath>

#include "hrc/eval/eval.h"

namespace hrc {
namespace {

std::string Number(double v) { return FormatSignificant(v, 10); }

double Finite(const nlohmann::json& v, const std::string& where) {
  if (!v.is_number()) throw RequestError(422, "field '" + where + "': expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw RequestError(422, "field '" + where + "': not a finite number");
  return x;
}

double Bounded(const nlohmann::json& v, const std::string& where, double bound) {
  const double x = Finite(v, where);
  if (std::abs(x) > bound) {
    throw RequestError(422, "field '" + where + "' = " + Number(x) + ": outside [" +
                                Number(-bound) + ", " + Number(bound) + "]");
  }
  return x;
}

double Time(const nlohmann::json& v, const std::string& where) {
  return Bounded(v, where, kMaxTrackTime);
}

Point2 Position(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 2) {
    throw RequestError(422, "field '" + where + "': expected [x, y] (m)");
  }
  return {Bounded(v[0], where + "[0]", kMaxTrackCoordinate),
          Bounded(v[1], where + "[1]", kMaxTrackCoordinate)};
}

bool AllFinite(const ZoneBelief& b) {
  for (double v : b) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

const nlohmann::json& Required(const nlohmann::json& object, const char* key,
                               const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) {
    throw RequestError(422, "field '" + where + (where.empty() ? "" : ".") + key + "': missing");
  }
  return *it;
}

// refuses keys of `object` (named `where`) outside `keys`
void OnlyKeys(const nlohmann::json& object, std::initializer_list<const char*> keys,
              const std::string& where) {
  if (!object.is_object()) {
    throw RequestError(422, "field '" + where + "': expected an object");
  }
  for (const auto& item : object.items()) {
    bool known = false;
    std::string list;
    for (const char* k : keys) {
      known = known || item.key() == k;
      list += (list.empty() ? "" : ", ") + std::string(k);
    }
    if (!known) {
      const std::string name = where.empty() ? item.key() : where + "." + item.key();
      throw RequestError(422, "field '" + name + "': unknown (expected " + list + ")");
    }
  }
}

nlohmann::json Zones(const Cell& cell, const ZoneBelief& b) {
  nlohmann::json out = nlohmann::json::object();
  for (int z = 0; z < cell.num_zones(); ++z) out[cell.zones()[z].label] = b[z];
  return out;
}

}  // namespace

TrackRequest TrackRequestFromJson(const nlohmann::json& body, const Process& process) {
  if (!body.is_object()) {
    throw RequestError(400, "the body must be a JSON object {\"session\": ..., \"ticks\": ...}");
  }
  OnlyKeys(body, {"session", "start", "ticks", "end"}, "");
  TrackRequest r;
  const nlohmann::json& session = Required(body, "session", "");
  if (!session.is_string() || session.get<std::string>().empty() ||
      session.get<std::string>().size() > kMaxSessionNameLength) {
    throw RequestError(422, "field 'session': expected a name of 1 to " +
                                std::to_string(kMaxSessionNameLength) + " characters");
  }
  r.session = session.get<std::string>();
  if (body.contains("start")) {
    const nlohmann::json& start = body["start"];
    OnlyKeys(start, {"t", "position", "line"}, "start");
    TrackRequest::Start s;
    s.t = Time(Required(start, "t", "start"), "start.t");
    s.position = Position(Required(start, "position", "start"), "start.position");
    s.line = LineFromJson(Required(start, "line", "start"), process, "start.line");
    r.start = s;
  }
  if (body.contains("ticks")) {
    const nlohmann::json& ticks = body["ticks"];
    if (!ticks.is_array()) throw RequestError(422, "field 'ticks': expected a list of ticks");
    r.ticks.reserve(ticks.size());
    for (size_t i = 0; i < ticks.size(); ++i) {
      const std::string where = "ticks[" + std::to_string(i) + "]";
      const nlohmann::json& tick = ticks[i];
      OnlyKeys(tick, {"t", "arrived", "line"}, where);
      TrackTick k;
      k.t = Time(Required(tick, "t", where), where + ".t");
      if (tick.contains("arrived")) {
        const nlohmann::json& arrived = tick["arrived"];
        if (!arrived.is_array() || arrived.size() > static_cast<size_t>(kVelocityHistory)) {
          throw RequestError(422, "field '" + where + ".arrived': expected a list of at most " +
                                      std::to_string(kVelocityHistory) + " measurements");
        }
        for (size_t j = 0; j < arrived.size(); ++j) {
          const std::string at = where + ".arrived[" + std::to_string(j) + "]";
          OnlyKeys(arrived[j], {"t", "position"}, at);
          Measurement m;
          m.t = Time(Required(arrived[j], "t", at), at + ".t");
          m.position = Position(Required(arrived[j], "position", at), at + ".position");
          k.arrived.push_back(m);
        }
      }
      if (tick.contains("line")) k.line = LineFromJson(tick["line"], process, where + ".line");
      r.ticks.push_back(std::move(k));
    }
  }
  if (body.contains("end")) {
    if (!body["end"].is_boolean()) throw RequestError(422, "field 'end': expected true/false");
    r.end = body["end"].get<bool>();
  }
  return r;
}

nlohmann::json TrackTicksToJson(const PerceptionLog& log, int first, int count,
                                const Process& process, ProcessState* last_line) {
  nlohmann::json ticks = nlohmann::json::array();
  nlohmann::json last = last_line ? LineToJson(*last_line, process) : nlohmann::json();
  for (int i = first; i < first + count; ++i) {
    const PerceptionTick& k = log.ticks[i];
    nlohmann::json tick = {{"t", k.t}};
    if (k.num_arrived > 0) {
      nlohmann::json arrived = nlohmann::json::array();
      for (int j = k.first_arrived; j < k.first_arrived + k.num_arrived; ++j) {
        const Measurement& m = log.arrived[j];
        arrived.push_back({{"t", m.t}, {"position", {m.position[0], m.position[1]}}});
      }
      tick["arrived"] = std::move(arrived);
    }
    nlohmann::json line = LineToJson(k.line, process);
    if (line != last) {
      tick["line"] = line;
      last = std::move(line);
      if (last_line) *last_line = k.line;
    }
    ticks.push_back(std::move(tick));
  }
  return ticks;
}

nlohmann::json TrackStartToJson(const Env& env) {
  // the twin's tracker starts from one exact measurement of the operator's start
  const Measurement& m = env.perception().tracker.arrived.back();
  return {{"t", env.twin().time()},
          {"position", {m.position[0], m.position[1]}},
          {"line", LineToJson(env.twin().state(), env.twin().process())}};
}

TrackSessions::TrackSessions(const Config& config, std::shared_ptr<const CellModel> cell,
                             int max_sessions, double ttl_s)
    : process_(cell->cell_ptr(), config.process, config.human),
      tracker_(config.perception),
      filter_(config.perception, config.human, process_, cell->layout()),
      max_sessions_(max_sessions),
      ttl_s_(ttl_s),
      max_speed_(config.perception.max_speed),
      // two measurements differ by up to 6 standard deviations of their noise (sqrt(2) sigma
      // per coordinate, both coordinates) even when the human stands still
      jump_m_(6 * 2 * config.perception.noise_std + 1e-6) {}

std::shared_ptr<TrackSessions::Session> TrackSessions::Find(const std::string& name, double now,
                                                            bool create) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = sessions_.find(name);
  if (it != sessions_.end() && now - it->second->last_used > ttl_s_) {
    sessions_.erase(it);
    it = sessions_.end();
  }
  if (it != sessions_.end()) {
    it->second->last_used = now;
    return it->second;
  }
  if (!create) {
    throw RequestError(404, "session '" + name + "': unknown or expired (start it: POST " +
                                "/v1/track with \"start\")");
  }
  // forget the expired ones before refusing a new one
  for (auto s = sessions_.begin(); s != sessions_.end();) {
    s = now - s->second->last_used > ttl_s_ ? sessions_.erase(s) : std::next(s);
  }
  if (static_cast<int>(sessions_.size()) >= max_sessions_) {
    throw RequestError(429, "session '" + name + "': " + std::to_string(max_sessions_) +
                                " sessions are live (--max-sessions); end one (\"end\": true) " +
                                "or let it expire");
  }
  auto session = std::make_shared<Session>();
  session->last_used = now;
  sessions_[name] = session;
  return session;
}

void TrackSessions::Apply(const TrackRequest& request, TrackSessionState* s) const {
  if (request.start) {
    const TrackRequest::Start& start = *request.start;
    *s = TrackSessionState();
    tracker_.Start(start.t, {start.t, start.position}, &s->tracker);
    filter_.Reset(start.t, start.line, &s->intent);
    s->line = start.line;
    s->t = start.t;
  }
  for (size_t i = 0; i < request.ticks.size(); ++i) {
    const TrackTick& tick = request.ticks[i];
    const std::string where = "field 'ticks[" + std::to_string(i) + "]";
    if (tick.t <= s->t) {
      throw RequestError(422, where + ".t' = " + Number(tick.t) +
                                  ": not after the session's time " + Number(s->t) +
                                  " (ticks move time forward)");
    }
    for (size_t j = 0; j < tick.arrived.size(); ++j) {
      const Measurement& m = tick.arrived[j];
      const std::string at = where + ".arrived[" + std::to_string(j) + "].t' = ";
      if (m.t > tick.t) {
        throw RequestError(422, at + Number(m.t) + ": after its tick's time " + Number(tick.t) +
                                    " (a measurement arrives after it is taken)");
      }
      const Measurement& last = s->tracker.arrived.back();
      if (m.t <= last.t) {
        throw RequestError(422, at + Number(m.t) + ": not after the latest measurement " +
                                    Number(last.t) + " (send each once, in time order)");
      }
      const double step =
          std::hypot(m.position[0] - last.position[0], m.position[1] - last.position[1]);
      if (step > max_speed_ * (m.t - last.t) + jump_m_) {
        throw RequestError(422, where + ".arrived[" + std::to_string(j) + "]': " + Number(step) +
                                    " m from the latest measurement in " + Number(m.t - last.t) +
                                    " s: faster than a human (" + "perception.max_speed " +
                                    Number(max_speed_) + " m/s plus the measurement noise)");
      }
      tracker_.Arrive(tick.t, m, &s->tracker);
    }
    s->fresh = !tick.arrived.empty();
    if (tick.line) s->line = *tick.line;
    const TrackerView view = tracker_.View(s->tracker, tick.t, s->fresh);
    if (!std::isfinite(view.velocity[0]) || !std::isfinite(view.velocity[1])) {
      throw RequestError(422, where + ".arrived': the measurements imply an infinite velocity " +
                                  "(times in s, positions in m)");
    }
    filter_.Update(tick.t, s->line, view, &s->intent);
    if (!AllFinite(s->intent.belief) || !std::isfinite(s->intent.standing_s)) {
      throw RequestError(422, where + "': the goal filter cannot follow these measurements");
    }
    s->t = tick.t;
    ++s->ticks;
  }
}

nlohmann::json TrackSessions::Track(const TrackRequest& request, double now) {
  std::shared_ptr<Session> session = Find(request.session, now, request.start.has_value());
  nlohmann::json reply;
  {
    std::unique_lock<std::mutex> lock(session->mutex);
    while (session->forgotten) {  // a refused start removed it while this request waited
      lock.unlock();
      session = Find(request.session, now, request.start.has_value());
      lock = std::unique_lock<std::mutex>(session->mutex);
    }
    // all or nothing: the ticks run on a copy that replaces the state once all are accepted
    TrackSessionState next = session->state;
    const bool started = next.tracker.arrived.count > 0;
    if (!request.start && !started) {  // its start is being applied or was refused
      throw RequestError(404, "session '" + request.session + "': not started (\"start\")");
    }
    try {
      Apply(request, &next);
    } catch (...) {
      // a refused first start leaves no session behind (it would hold a place until it expires)
      if (!started) Forget(request.session, session.get());
      throw;
    }
    session->state = next;
    const TrackerView view = tracker_.View(next.tracker, next.t, next.fresh);
    const IntentEstimate e = filter_.Estimate(next.intent, view, next.line);
    reply = {
        {"session", request.session},
        {"t", next.t},
        {"ticks", next.ticks},
        {"measured",
         {{"position", {view.position[0], view.position[1]}},
          {"velocity", {view.velocity[0], view.velocity[1]}},
          {"age_s", view.age_s}}},
        {"estimate",
         {{"zone_posterior", Zones(process_.cell(), e.belief)},
          {"standing_zone", e.standing_zone == kZoneNone
                                ? nlohmann::json()
                                : nlohmann::json(process_.cell().zones()[e.standing_zone].label)},
          {"arrive_s", e.arrive_s},
          {"leave_s", e.leave_s},
          {"standing_s", e.standing_s},
          {"next_zone_posterior", Zones(process_.cell(), e.next)}}}};
    if (request.end) Forget(request.session, session.get());
  }
  return reply;
}

void TrackSessions::Forget(const std::string& name, Session* session) {
  session->forgotten = true;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = sessions_.find(name);
  if (it != sessions_.end() && it->second.get() == session) sessions_.erase(it);
}

PerceivedHuman TrackSessions::Perceive(const std::string& name, const ProcessState& line,
                                       double now) {
  std::shared_ptr<Session> session = Find(name, now, false);
  std::lock_guard<std::mutex> lock(session->mutex);
  const TrackSessionState& s = session->state;
  if (session->forgotten || s.tracker.arrived.count == 0) {
    throw RequestError(404, "session '" + name + "': not started (POST /v1/track with \"start\")");
  }
  PerceivedHuman p;
  p.view = tracker_.View(s.tracker, s.t, s.fresh);
  p.intent = filter_.Estimate(s.intent, p.view, line);
  return p;
}

int TrackSessions::size(double now) {
  std::lock_guard<std::mutex> lock(mutex_);
  int n = 0;
  for (const auto& [name, s] : sessions_) n += now - s->last_used <= ttl_s_;
  return n;
}

}  // namespace hrc
