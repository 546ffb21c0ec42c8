#include "hrc/serve/server.h"

#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <semaphore>
#include <sstream>
#include <vector>

#include "hrc/base/clock.h"
#include "hrc/base/file_io.h"
#include "hrc/base/text.h"
#include "hrc/env/policy.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/ppo.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/track_session.h"
#include "hrc/twin/cell_model.h"
#include "http_server.h"

namespace hrc {
namespace {

// the latencies kept for the quantiles of /v1/metrics (the most recent act requests)
constexpr size_t kLatencyWindow = 10000;

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

HttpReply Error(int status, const std::string& what) {
  HttpReply r;
  r.status = status;
  r.body = nlohmann::json{{"error", PrintableLine(what)}}.dump() + "\n";
  return r;
}

// the reason in a parse error of the JSON library, without its "[json.exception...] " prefix
std::string ParseErrorReason(const std::string& what) {
  const size_t at = what.find("] ");
  std::string reason = at == std::string::npos ? what : what.substr(at + 2);
  const size_t colon = reason.find(": ");
  if (reason.rfind("parse error", 0) == 0 && colon != std::string::npos) {
    reason = reason.substr(colon + 2);
  }
  return reason;
}

// the endpoint a path is counted under in /v1/metrics (any other path is "other": a client
// cannot grow the table)
std::string EndpointName(const std::string& path) {
  for (const char* known :
       {"/v1/act", "/v1/track", "/v1/schema", "/v1/health", "/v1/metrics", "/v1/reload"}) {
    if (path == known) return path;
  }
  return "other";
}

// the content types httplib parses as forms (and whose bodies it limits to 8 KiB)
bool IsFormType(const std::string& type) {
  return type.rfind("application/x-www-form-urlencoded", 0) == 0 ||
         type.rfind("multipart/form-data", 0) == 0;
}

std::string FormRefusal(const std::string& type) {
  return "Content-Type " + type + ": send the body as application/json";
}

HttpReply Json(const nlohmann::json& j) {
  HttpReply r;
  r.body = j.dump() + "\n";
  return r;
}

// a loaded policy: its factory and a pool of instances (one per request in flight)
struct Loaded {
  std::string path, id;
  PolicyFactory make;
  std::mutex mutex;
  std::vector<std::unique_ptr<Policy>> idle;

  std::unique_ptr<Policy> Acquire() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!idle.empty()) {
        std::unique_ptr<Policy> p = std::move(idle.back());
        idle.pop_back();
        return p;
      }
    }
    return make();
  }
  void Release(std::unique_ptr<Policy> p) {
    std::lock_guard<std::mutex> lock(mutex);
    idle.push_back(std::move(p));
  }
};

}  // namespace

long ResidentMemoryBytes() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  if (!(in >> pages >> resident)) return 0;
  return resident * sysconf(_SC_PAGESIZE);
}

struct PolicyServer::Impl {
  Config config;
  ServerOptions options;
  PerceptionMode mode = PerceptionMode::kOracle;

  mutable std::mutex policy_mutex;
  std::shared_ptr<Loaded> policy;
  std::unique_ptr<TrackSessions> sessions;  // tracked mode

  // metrics
  std::mutex metrics_mutex;
  std::map<std::string, std::map<int, long>> requests;  // by endpoint and status
  std::vector<double> latencies;                        // act, seconds, a ring
  size_t latency_next = 0;
  long reloads = 0;

  std::unique_ptr<BoundedHttpServer> http;
  std::unique_ptr<std::counting_semaphore<>> handlers;  // options.threads at once
  mutable std::mutex listen_mutex;
  mutable std::condition_variable listen_cv;
  int bound_port = 0;
  bool listen_done = false;
  std::atomic<bool> stop_requested{false};  // Stop may come before Listen has bound

  std::shared_ptr<Loaded> Load(const std::string& path) const {
    auto loaded = std::make_shared<Loaded>();
    loaded->path = path;
    const std::string file = CheckpointPath(path);
    loaded->make = TrainedPolicyFactory(path, false, mode, config.perception.intent_leave_model);
    // the id: the run's name and a prefix of the checkpoint's checksum
    std::filesystem::path p = std::filesystem::path(file).lexically_normal();
    std::string name = p.parent_path().filename().string();
    if (name.empty()) name = p.stem().string();
    char hex[17];
    std::snprintf(hex, sizeof(hex), "%016llx",
                  static_cast<unsigned long long>(Fnv1a64(ReadFile(file, "checkpoint"))));
    loaded->id = name + "@" + std::string(hex).substr(0, 12);
    return loaded;
  }

  std::shared_ptr<Loaded> Current() const {
    std::lock_guard<std::mutex> lock(policy_mutex);
    return policy;
  }

  void Count(const std::string& endpoint, int status, double seconds, bool act) {
    std::lock_guard<std::mutex> lock(metrics_mutex);
    ++requests[endpoint][status];
    if (act && status == 200) {
      if (latencies.size() < kLatencyWindow) {
        latencies.push_back(seconds);
      } else {
        latencies[latency_next] = seconds;
        latency_next = (latency_next + 1) % kLatencyWindow;
      }
    }
  }

  static nlohmann::json Parse(const std::string& body) {
    try {
      return nlohmann::json::parse(body);
    } catch (const nlohmann::json::parse_error& e) {
      throw RequestError(400, "malformed JSON at byte " + std::to_string(e.byte) + ": " +
                                  ParseErrorReason(e.what()));
    } catch (const nlohmann::json::out_of_range&) {
      // nlohmann's number overflow (e.g. 1e400): a number no double can hold
      throw RequestError(400,
                         "malformed JSON: a number outside the range of a double "
                         "(about +-1.8e308)");
    } catch (const nlohmann::json::exception&) {
      throw RequestError(400, "malformed JSON");
    }
  }

  // the observation of an act request's cell state; tracked mode adds what its session perceives
  // (oracle and seed mode perceive nothing: the state holds every field)
  Observation ActObservation(const nlohmann::json& request) {
    if (mode != PerceptionMode::kTracked) return ObservationFromCellState(mode, request["state"]);
    const auto session = request.find("session");
    if (session == request.end()) {
      throw RequestError(422,
                         "field 'session': missing (a tracked-mode policy decides from the goal "
                         "filter of the session streaming to /v1/track)");
    }
    if (!session->is_string()) throw RequestError(422, "field 'session': expected a name");
    std::vector<double> raw = RawFromCellState(mode, request["state"]);
    const ProcessState line = LineFromRaw(mode, raw.data(), config.process, "state");
    const PerceivedHuman perceived =
        sessions->Perceive(session->get<std::string>(), line, MonotonicSeconds());
    return ObservationFromRaw(mode, std::move(raw), &perceived);
  }

  HttpReply Track(const std::string& body) {
    if (!sessions) {
      throw RequestError(409, "/v1/track: the served policy observes in " +
                                  ObservationLayoutName(mode) +
                                  " mode (no goal filter); serve a tracked-mode policy "
                                  "(perception.mode=tracked)");
    }
    return Json(
        sessions->Track(TrackRequestFromJson(Parse(body), config.process), MonotonicSeconds()));
  }

  HttpReply Act(const std::string& body, double t0) {
    const nlohmann::json request = Parse(body);
    if (!request.is_object()) {
      throw RequestError(400,
                         "the body must be a JSON object {\"state\": ..., \"action_mask\": ...}");
    }
    for (const auto& item : request.items()) {
      if (item.key() != "state" && item.key() != "action_mask" && item.key() != "session") {
        throw RequestError(
            422, "field '" + item.key() + "': unknown (expected state, action_mask, session)");
      }
    }
    if (!request.contains("state")) throw RequestError(422, "field 'state': missing");
    if (!request.contains("action_mask")) throw RequestError(422, "field 'action_mask': missing");
    const Observation obs = ActObservation(request);
    const ActionMask mask = ActionMaskFromJson(request["action_mask"]);
    std::shared_ptr<Loaded> served = Current();  // in flight: finishes on this one
    std::unique_ptr<Policy> p = served->Acquire();
    std::optional<PolicyOutput> out = p->Evaluate(obs, mask);
    served->Release(std::move(p));
    if (!out) throw RequestError(500, "the served policy does not evaluate observations");
    nlohmann::json probs = nlohmann::json::array();
    for (double v : out->probabilities) probs.push_back(v);
    return Json({{"action", out->action},
                 {"action_name", ActionName(out->action)},
                 {"probabilities", probs},
                 // null for an actor whose critic read the oracle fields (not deployed)
                 {"value", out->value ? nlohmann::json(*out->value) : nlohmann::json(nullptr)},
                 {"policy", served->id},
                 {"server_time_ms", (MonotonicSeconds() - t0) * 1e3}});
  }

  std::string Metrics() {
    std::lock_guard<std::mutex> lock(metrics_mutex);
    std::ostringstream s;
    s << "# HELP hrc_requests_total Requests answered, by endpoint and HTTP status.\n"
      << "# TYPE hrc_requests_total counter\n";
    long errors = 0;
    for (const auto& [endpoint, by_status] : requests) {
      for (const auto& [status, n] : by_status) {
        s << "hrc_requests_total{endpoint=\"" << endpoint << "\",status=\"" << status << "\"} " << n
          << "\n";
        if (status >= 400) errors += n;
      }
    }
    s << "# HELP hrc_request_errors_total Requests answered with a 4xx or 5xx status.\n"
      << "# TYPE hrc_request_errors_total counter\nhrc_request_errors_total " << errors << "\n";
    std::vector<double> sorted = latencies;
    std::sort(sorted.begin(), sorted.end());
    s << "# HELP hrc_act_latency_seconds Server time of /v1/act (the last " << kLatencyWindow
      << " successful requests).\n# TYPE hrc_act_latency_seconds summary\n";
    for (double q : {0.5, 0.9, 0.99}) {
      const double v =
          sorted.empty() ? 0 : sorted[std::min(sorted.size() - 1, size_t(q * sorted.size()))];
      s << "hrc_act_latency_seconds{quantile=\"" << q << "\"} " << v << "\n";
    }
    s << "hrc_act_latency_seconds_count " << sorted.size() << "\n";
    s << "# HELP hrc_policy_reloads_total Policies swapped in by /v1/reload or SIGHUP.\n"
      << "# TYPE hrc_policy_reloads_total counter\nhrc_policy_reloads_total " << reloads << "\n";
    if (sessions) {
      s << "# HELP hrc_sessions Live cell sessions (tracked mode).\n"
        << "# TYPE hrc_sessions gauge\nhrc_sessions " << sessions->size(MonotonicSeconds()) << "\n";
    }
    s << "# HELP process_resident_memory_bytes Resident memory of the server.\n"
      << "# TYPE process_resident_memory_bytes gauge\nprocess_resident_memory_bytes "
      << ResidentMemoryBytes() << "\n";
    return s.str();
  }
};

PolicyServer::PolicyServer(const Config& config, ServerOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = config;
  m.options = std::move(options);
  m.mode = config.perception.mode;
  if (!IsLoopback(m.options.host) && m.options.token.empty()) {
    throw std::invalid_argument("--host " + m.options.host +
                                ": binding beyond loopback needs --token-file (a bearer token "
                                "every request must carry)");
  }
  if (m.options.max_sessions < 1 || !(m.options.session_ttl_s > 0)) {
    throw std::invalid_argument("--max-sessions and --session-ttl must be positive");
  }
  if (m.options.threads < 1 || m.options.max_connections < 1 || !(m.options.read_timeout_s > 0) ||
      !(m.options.keep_alive_s > 0)) {
    throw std::invalid_argument(
        "--threads, --max-connections, --read-timeout and --keep-alive must be positive");
  }
  HttpLimits limits;
  limits.request_timeout_s = m.options.read_timeout_s;
  limits.keep_alive_s = m.options.keep_alive_s;
  limits.max_connections = m.options.max_connections;
  m.http = std::make_unique<BoundedHttpServer>(limits);
  m.handlers = std::make_unique<std::counting_semaphore<>>(m.options.threads);
  m.policy = m.Load(m.options.policy);
  if (m.mode == PerceptionMode::kTracked) {
    m.sessions = std::make_unique<TrackSessions>(config, CellModel::Load(config.env.mjcf)->layout(),
                                                 m.options.max_sessions, m.options.session_ttl_s);
  }
}

PolicyServer::~PolicyServer() { Stop(); }

std::string PolicyServer::policy_id() const { return impl_->Current()->id; }

std::string PolicyServer::Reload(const std::string& policy) {
  Impl& m = *impl_;
  std::shared_ptr<Loaded> next = m.Load(policy.empty() ? m.Current()->path : policy);
  {
    std::lock_guard<std::mutex> lock(m.policy_mutex);
    m.policy = next;
  }
  {
    std::lock_guard<std::mutex> lock(m.metrics_mutex);
    ++m.reloads;
  }
  return next->id;
}

HttpReply PolicyServer::Handle(const std::string& method, const std::string& path,
                               const std::string& authorization, const std::string& body) {
  Impl& m = *impl_;
  const double t0 = MonotonicSeconds();
  HttpReply reply;
  std::string endpoint = path;
  try {
    if (!m.options.token.empty() && authorization != "Bearer " + m.options.token) {
      throw RequestError(401, "missing or wrong bearer token (Authorization: Bearer ...)");
    }
    if (path == "/v1/act") {
      if (method != "POST") throw RequestError(405, "/v1/act: use POST");
      reply = m.Act(body, t0);
    } else if (path == "/v1/track") {
      if (method != "POST") throw RequestError(405, "/v1/track: use POST");
      reply = m.Track(body);
    } else if (path == "/v1/schema") {
      if (method != "GET") throw RequestError(405, "/v1/schema: use GET");
      reply = Json(CellStateSchema(m.mode));
    } else if (path == "/v1/health") {
      if (method != "GET") throw RequestError(405, "/v1/health: use GET");
      nlohmann::json health = {
          {"status", "ok"}, {"policy", m.Current()->id}, {"layout", ObservationLayoutName(m.mode)}};
      if (m.sessions) health["sessions"] = m.sessions->size(MonotonicSeconds());
      reply = Json(health);
    } else if (path == "/v1/metrics") {
      if (method != "GET") throw RequestError(405, "/v1/metrics: use GET");
      reply.content_type = "text/plain; version=0.0.4";
      reply.body = m.Metrics();
    } else if (path == "/v1/reload") {
      if (method != "POST") throw RequestError(405, "/v1/reload: use POST");
      std::string policy;
      if (!body.empty()) {
        const nlohmann::json j = Impl::Parse(body);
        if (!j.is_object() || (j.contains("policy") && !j["policy"].is_string()) ||
            j.size() > (j.contains("policy") ? 1u : 0u)) {
          throw RequestError(422, "body: expected {} or {\"policy\": \"RUN_DIR|CKPT\"}");
        }
        if (j.contains("policy")) policy = j["policy"].get<std::string>();
      }
      try {
        reply = Json({{"policy", Reload(policy)}});
      } catch (const CheckpointError& e) {
        throw RequestError(
            422, std::string("reload refused, still serving ") + policy_id() + ": " + e.what());
      }
    } else {
      endpoint = "other";
      throw RequestError(404, path + ": no such endpoint (/v1/act, /v1/track, /v1/schema, " +
                                  "/v1/health, /v1/metrics, /v1/reload)");
    }
  } catch (const RequestError& e) {
    reply = Error(e.status(), e.what());
  } catch (const std::exception& e) {
    reply = Error(500, e.what());
  }
  m.Count(endpoint, reply.status, MonotonicSeconds() - t0, path == "/v1/act");
  return reply;
}

void PolicyServer::Listen() {
  Impl& m = *impl_;
  httplib::Server& http = *m.http;
  http.set_payload_max_length(m.options.max_body_bytes);
  http.set_tcp_nodelay(true);
  auto serve = [this](const httplib::Request& req, httplib::Response& res) {
    HttpReply r;
    const std::string type = req.get_header_value("Content-Type");
    if (IsFormType(type)) {
      r = Error(415, FormRefusal(type));
      impl_->Count(EndpointName(req.path), r.status, 0, false);
    } else {
      // the handlers run at most options.threads at once; connections wait here, not in line
      // for a thread
      impl_->handlers->acquire();
      try {
        r = Handle(req.method, req.path, req.get_header_value("Authorization"), req.body);
      } catch (...) {
        impl_->handlers->release();
        throw;
      }
      impl_->handlers->release();
    }
    res.status = r.status;
    res.set_content(r.body, r.content_type.c_str());
  };
  http.Get(".*", serve);
  http.Post(".*", serve);
  http.Put(".*", serve);
  http.Delete(".*", serve);
  // what httplib refuses itself (a body over the limit, a bad request line) gets a JSON line too
  const size_t limit = m.options.max_body_bytes;
  http.set_error_handler([this, limit](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    std::string what = "bad request";
    const std::string type = req.get_header_value("Content-Type");
    if (BoundedHttpServer::RequestTimedOut()) {
      res.status = 408;
      what = impl_->http->TimeoutMessage();
    } else if (IsFormType(type)) {
      // httplib reads form bodies with a limit of its own (8 KiB); the type is refused anyway
      res.status = 415;
      what = FormRefusal(type);
    } else if (res.status == 413) {
      what = "body over the limit of " + std::to_string(limit) + " bytes (--max-body)";
    } else if (res.status == 414) {
      what = "request line over cpp-httplib's limit of 8192 bytes";
    }
    res.set_content(nlohmann::json{{"error", what}}.dump() + "\n", "application/json");
    impl_->Count(EndpointName(req.path), res.status, 0, false);
  });
  int port = m.options.port;
  bool ok;
  if (port == 0) {
    port = http.bind_to_any_port(m.options.host.c_str());
    ok = port > 0;
  } else {
    ok = http.bind_to_port(m.options.host.c_str(), port);
  }
  if (ok) m.http->WidenBacklog(std::max(64, m.options.max_connections));
  {
    std::lock_guard<std::mutex> lock(m.listen_mutex);
    m.bound_port = ok ? port : 0;
    m.listen_done = true;
  }
  m.listen_cv.notify_all();
  if (!ok) {
    throw std::runtime_error(m.options.host + ":" + std::to_string(m.options.port) +
                             ": cannot listen (address in use or not available)");
  }
  if (!m.stop_requested) http.listen_after_bind();
}

void PolicyServer::Stop() {
  if (!impl_) return;
  impl_->stop_requested = true;
  if (impl_->http) impl_->http->stop();
}

int PolicyServer::port() const {
  std::lock_guard<std::mutex> lock(impl_->listen_mutex);
  return impl_->bound_port;
}

int PolicyServer::WaitUntilListening() const {
  std::unique_lock<std::mutex> lock(impl_->listen_mutex);
  impl_->listen_cv.wait(lock, [this] { return impl_->listen_done; });
  return impl_->bound_port;
}

}  // namespace hrc
