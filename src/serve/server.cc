#include "hrc/serve/server.h"

#include <unistd.h>

#include <algorithm>
#include <array>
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
#include <set>
#include <sstream>
#include <vector>

#include "hrc/base/clock.h"
#include "hrc/base/file_io.h"
#include "hrc/base/text.h"
#include "hrc/env/policy.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/ppo.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/openapi.h"
#include "hrc/serve/track_session.h"
#include "hrc/twin/cell_check.h"
#include "hrc/twin/cell_model.h"
#include "http_server.h"

namespace hrc {
namespace {

// the upper bounds (s) of the act latency histogram's buckets (Prometheus' le), +Inf after them
constexpr double kLatencyBuckets[] = {0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005,
                                      0.01,   0.025,   0.05,   0.1,   0.25,   1.0};
constexpr size_t kNumLatencyBuckets = sizeof(kLatencyBuckets) / sizeof(kLatencyBuckets[0]);

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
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
std::string EndpointName(const std::string& path) { return FindEndpoint(path) ? path : "other"; }

// the content types of form bodies (refused: the bodies are JSON)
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

HttpReply ErrorReply(int status, const std::string& what) {
  HttpReply r;
  r.status = status;
  r.body = nlohmann::json{{"error", PrintableLine(what)}}.dump() + "\n";
  return r;
}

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
  std::shared_ptr<const CellModel> cell;  // the served cell
  std::unique_ptr<Process> process;       // its rules and numbers (cell states, masks)

  mutable std::mutex policy_mutex;
  std::shared_ptr<Loaded> policy;
  std::unique_ptr<TrackSessions> sessions;  // tracked mode

  // metrics
  std::mutex metrics_mutex;
  std::map<std::string, std::map<int, long>> requests;  // by endpoint and status
  // the act latency histogram: counts per bucket (not cumulative; the last is +Inf), sum, count
  std::array<long, kNumLatencyBuckets + 1> latency_counts{};
  double latency_sum = 0;
  long latency_count = 0;
  long reloads = 0;

  std::unique_ptr<HttpServer> http;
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
    loaded->make = TrainedPolicyFactory(path, false, mode, config.perception.intent_leave_model,
                                        Cell::Load(config.env.cell));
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

  // the answer to a request that is refused on its headers (nullopt: it goes on)
  std::optional<HttpReply> Refusal(const std::string& method, const std::string& path,
                                   const std::string& authorization,
                                   const std::string& content_type) const;

  std::shared_ptr<Loaded> Current() const {
    std::lock_guard<std::mutex> lock(policy_mutex);
    return policy;
  }

  void Count(const std::string& endpoint, int status, double seconds, bool act) {
    std::lock_guard<std::mutex> lock(metrics_mutex);
    ++requests[endpoint][status];
    if (act && status == 200) {
      size_t b = 0;
      while (b < kNumLatencyBuckets && seconds > kLatencyBuckets[b]) ++b;
      ++latency_counts[b];
      latency_sum += seconds;
      ++latency_count;
    }
  }

  // a body as JSON; a key given twice in one object is refused (422 naming it): a gateway that
  // kept the first value would see another request than the policy
  static nlohmann::json Parse(const std::string& body) {
    // per open object or array: the keys seen (objects) and the name it is known by
    struct Open {
      bool object;
      std::string name;
      std::set<std::string> keys;
      std::string last;
    };
    std::vector<Open> open;
    auto name_of_next = [&open]() -> std::string {
      if (open.empty()) return "";
      const Open& o = open.back();
      return o.object ? (o.name.empty() ? "" : o.name + ".") + o.last : o.name + "[]";
    };
    auto no_duplicates = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
      using Event = nlohmann::json::parse_event_t;
      if (event == Event::object_start || event == Event::array_start) {
        open.push_back({event == Event::object_start, name_of_next(), {}, ""});
      } else if (event == Event::object_end || event == Event::array_end) {
        if (!open.empty()) open.pop_back();
      } else if (event == Event::key && !open.empty()) {
        Open& o = open.back();
        o.last = parsed.get<std::string>();
        if (!o.keys.insert(o.last).second) {
          throw RequestError(422, "field '" + name_of_next() +
                                      "': given twice in one object (a body must mean one "
                                      "thing: send each key once)");
        }
      }
      return true;
    };
    try {
      return nlohmann::json::parse(body, no_duplicates);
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
    if (mode != PerceptionMode::kTracked) {
      return ObservationFromCellState(*process, mode, request["state"]);
    }
    const auto session = request.find("session");
    if (session == request.end()) {
      throw RequestError(422,
                         "field 'session': missing (a tracked-mode policy decides from the goal "
                         "filter of the session streaming to /v1/track)");
    }
    if (!session->is_string()) throw RequestError(422, "field 'session': expected a name");
    std::vector<double> raw = RawFromCellState(process->cell(), mode, request["state"]);
    const ProcessState line = LineFromRaw(mode, raw.data(), *process, "state");
    const PerceivedHuman perceived =
        sessions->Perceive(session->get<std::string>(), line, MonotonicSeconds());
    return ObservationFromRaw(*process, mode, std::move(raw), &perceived);
  }

  HttpReply Track(const std::string& body) {
    if (!sessions) {
      throw RequestError(409, "/v1/track: the served policy observes in " +
                                  ObservationLayoutName(mode) +
                                  " mode (no goal filter); serve a tracked-mode policy "
                                  "(perception.mode=tracked)");
    }
    return Json(sessions->Track(TrackRequestFromJson(Parse(body), *process), MonotonicSeconds()));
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
    const ActionMask mask = ActionMaskFromJson(request["action_mask"], process->num_actions());
    std::shared_ptr<Loaded> served = Current();  // in flight: finishes on this one
    std::unique_ptr<Policy> p = served->Acquire();
    std::optional<PolicyOutput> out = p->Evaluate(obs, mask);
    served->Release(std::move(p));
    if (!out) throw RequestError(500, "the served policy does not evaluate observations");
    nlohmann::json probs = nlohmann::json::array();
    for (int a = 0; a < process->num_actions(); ++a) probs.push_back(out->probabilities[a]);
    return Json({{"action", out->action},
                 {"action_name", process->cell().ActionName(out->action)},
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
    s << "# HELP hrc_act_latency_seconds Server time of successful /v1/act requests.\n"
      << "# TYPE hrc_act_latency_seconds histogram\n";
    long cumulative = 0;
    for (size_t b = 0; b <= kNumLatencyBuckets; ++b) {
      cumulative += latency_counts[b];
      s << "hrc_act_latency_seconds_bucket{le=\""
        << (b < kNumLatencyBuckets ? FormatSignificant(kLatencyBuckets[b], 6) : "+Inf") << "\"} "
        << cumulative << "\n";
    }
    s << "hrc_act_latency_seconds_sum " << FormatSignificant(latency_sum, 9) << "\n"
      << "hrc_act_latency_seconds_count " << latency_count << "\n";
    s << "# HELP hrc_policy_reloads_total Policies swapped in by /v1/reload or SIGHUP.\n"
      << "# TYPE hrc_policy_reloads_total counter\nhrc_policy_reloads_total " << reloads << "\n";
    if (sessions) {
      s << "# HELP hrc_sessions Live cell sessions (tracked mode).\n"
        << "# TYPE hrc_sessions gauge\nhrc_sessions " << sessions->size(MonotonicSeconds()) << "\n";
    }
    int connections = -1;  // none before Listen (Handle called in-process)
    {
      std::lock_guard<std::mutex> lock(listen_mutex);
      if (http) connections = http->connections();
    }
    if (connections >= 0) {
      s << "# HELP hrc_connections Client connections open now.\n"
        << "# TYPE hrc_connections gauge\nhrc_connections " << connections << "\n";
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
  m.cell = CellModel::ForConfig(config.env);
  m.process = std::make_unique<Process>(m.cell->cell_ptr(), config.process, config.human);
  CheckActions(Process(m.cell->cell_ptr(), ProcessConfig{}));
  CheckOrder(*m.process);
  if (!IsLoopback(m.options.host) && m.options.token.empty()) {
    throw std::invalid_argument("--host " + m.options.host +
                                ": binding beyond loopback needs --token-file (a bearer token "
                                "every request must carry)");
  }
  if (m.options.max_sessions < 1 || !(m.options.session_ttl_s > 0)) {
    throw std::invalid_argument("--max-sessions and --session-ttl must be positive");
  }
  if (m.options.threads < 1 || m.options.max_connections < 1 || !(m.options.read_timeout_s > 0) ||
      !(m.options.keep_alive_s > 0) || m.options.max_body_bytes < 1 ||
      m.options.max_header_bytes < 256) {
    throw std::invalid_argument(
        "--threads, --max-connections, --read-timeout, --keep-alive and --max-body must be "
        "positive, --max-header at least 256 bytes");
  }
  m.handlers = std::make_unique<std::counting_semaphore<>>(m.options.threads);
  m.policy = m.Load(m.options.policy);
  if (m.mode == PerceptionMode::kTracked) {
    m.sessions = std::make_unique<TrackSessions>(config, m.cell, m.options.max_sessions,
                                                 m.options.session_ttl_s);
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

std::optional<HttpReply> PolicyServer::Impl::Refusal(const std::string& method,
                                                     const std::string& path,
                                                     const std::string& authorization,
                                                     const std::string& content_type) const {
  // the token first, for every path and method: nothing else is told without it
  if (!options.token.empty() && authorization != "Bearer " + options.token) {
    HttpReply r = ErrorReply(401, "missing or wrong bearer token (Authorization: Bearer ...)");
    r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"hrc_serve\"");
    return r;
  }
  const Endpoint* endpoint = FindEndpoint(path);
  if (!endpoint) {
    std::string known;
    for (const Endpoint& e : Endpoints())
      known += (known.empty() ? "" : ", ") + std::string(e.path);
    return ErrorReply(404, path + ": no such endpoint (" + known + ")");
  }
  if (method != endpoint->method) {
    HttpReply r = ErrorReply(405, path + ": use " + endpoint->method + " (not " + method + ")");
    r.headers.emplace_back("Allow", endpoint->method);
    return r;
  }
  if (IsFormType(content_type)) return ErrorReply(415, FormRefusal(content_type));
  return std::nullopt;
}

std::optional<HttpReply> PolicyServer::Admit(const std::string& method, const std::string& path,
                                             const std::string& authorization,
                                             const std::string& content_type) {
  std::optional<HttpReply> r = impl_->Refusal(method, path, authorization, content_type);
  if (r) impl_->Count(EndpointName(path), r->status, 0, false);
  return r;
}

HttpReply PolicyServer::Handle(const std::string& method, const std::string& path,
                               const std::string& authorization, const std::string& body) {
  Impl& m = *impl_;
  const double t0 = MonotonicSeconds();
  HttpReply reply;
  try {
    if (std::optional<HttpReply> refused = m.Refusal(method, path, authorization, "")) {
      reply = std::move(*refused);
    } else if (path == "/v1/act") {
      reply = m.Act(body, t0);
    } else if (path == "/v1/track") {
      reply = m.Track(body);
    } else if (path == "/v1/schema") {
      reply = Json(CellStateSchema(m.process->cell(), m.mode));
    } else if (path == "/v1/health") {
      nlohmann::json health = {
          {"status", "ok"}, {"policy", m.Current()->id}, {"layout", ObservationLayoutName(m.mode)}};
      if (m.sessions) health["sessions"] = m.sessions->size(MonotonicSeconds());
      reply = Json(health);
    } else if (path == "/v2/health/live") {
      reply = Json({{"live", true}});
    } else if (path == "/v2/health/ready") {
      // ready while a policy is loaded and the server takes requests (not once it stops)
      const bool ready = m.Current() != nullptr && !m.stop_requested;
      reply = Json({{"ready", ready}});
      if (!ready) reply.status = 503;
    } else if (path == "/v1/openapi.json") {
      reply = Json(OpenApiDocument(m.process->cell(), m.mode, m.Current()->id,
                                   m.options.max_body_bytes, !m.options.token.empty()));
    } else if (path == "/v1/metrics") {
      reply.content_type = "text/plain; version=0.0.4";
      reply.body = m.Metrics();
    } else if (path == "/v1/reload") {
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
      throw std::logic_error(path + ": in the endpoint table but not handled");
    }
  } catch (const RequestError& e) {
    reply = ErrorReply(e.status(), e.what());
  } catch (const std::exception& e) {
    reply = ErrorReply(500, e.what());
  }
  m.Count(EndpointName(path), reply.status, MonotonicSeconds() - t0, path == "/v1/act");
  return reply;
}

void PolicyServer::Listen() {
  Impl& m = *impl_;
  HttpLimits limits;
  limits.request_timeout_s = m.options.read_timeout_s;
  limits.keep_alive_s = m.options.keep_alive_s;
  limits.max_connections = m.options.max_connections;
  limits.max_body_bytes = m.options.max_body_bytes;
  limits.max_header_bytes = m.options.max_header_bytes;
  HttpHandlers handlers;
  handlers.admit = [this](const HttpRequestHead& head) {
    return Admit(head.method, head.path, head.authorization, head.content_type);
  };
  handlers.handle = [this](const HttpRequestHead& head, const std::string& body) {
    // the handlers run at most options.threads at once; connections wait here, not in line
    // for a thread
    impl_->handlers->acquire();
    struct Release {
      std::counting_semaphore<>* s;
      ~Release() { s->release(); }
    } release{impl_->handlers.get()};
    return Handle(head.method, head.path, head.authorization, body);
  };
  handlers.refused = [this](const std::string& path, int status) {
    impl_->Count(EndpointName(path), status, 0, false);
  };
  {
    std::lock_guard<std::mutex> lock(m.listen_mutex);
    m.http = std::make_unique<HttpServer>(limits, std::move(handlers));
  }
  int port = 0;
  std::string failure;
  try {
    port = m.http->Bind(m.options.host, m.options.port);
  } catch (const std::runtime_error& e) {
    failure = e.what();
  }
  {
    std::lock_guard<std::mutex> lock(m.listen_mutex);
    m.bound_port = port;
    m.listen_done = true;
  }
  m.listen_cv.notify_all();
  if (!failure.empty()) throw std::runtime_error(failure);
  if (!m.stop_requested) m.http->Serve();
}

void PolicyServer::Stop() {
  if (!impl_) return;
  impl_->stop_requested = true;
  std::lock_guard<std::mutex> lock(impl_->listen_mutex);
  if (impl_->http) impl_->http->Stop();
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
