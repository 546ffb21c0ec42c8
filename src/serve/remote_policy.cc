#include "hrc/serve/remote_policy.h"

#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hrc/base/config.h"
#include "hrc/base/text.h"
#include "hrc/env/observation.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/track_session.h"

namespace hrc {
namespace {

// the server a --remote URL names
struct Endpoint {
  std::string host;  // a name, an IPv4 address or an IPv6 address (without its brackets)
  int port = 0;
};

// parses `url` of the form http://HOST:PORT (one trailing '/' allowed); throws ConfigError
// naming the URL, the expected form and what is wrong with it
Endpoint ParseUrl(const std::string& url) {
  auto refuse = [&](const std::string& problem) {
    throw ConfigError("--remote '" + PrintableLine(url, 200) +
                      "': expected a URL of the form http://HOST:PORT (" + problem + ")");
  };
  const std::string scheme = "http://";
  const size_t sep = url.find("://");
  if (sep == std::string::npos) refuse("no scheme: it starts with http://");
  if (url.compare(0, sep, "http") != 0) {
    refuse("scheme '" + PrintableLine(url.substr(0, sep), 40) + "': hrc_serve speaks plain http");
  }
  std::string rest = url.substr(scheme.size());
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  Endpoint e;
  size_t colon;
  if (!rest.empty() && rest[0] == '[') {
    // [IPv6]:PORT
    const size_t close = rest.find(']');
    if (close == std::string::npos) refuse("an IPv6 host without its closing ']'");
    e.host = rest.substr(1, close - 1);
    if (e.host.empty() ||
        e.host.find_first_not_of("0123456789abcdefABCDEF:.") != std::string::npos) {
      refuse("'" + PrintableLine(e.host, 80) + "' is not an IPv6 address");
    }
    colon = close + 1;
    if (colon >= rest.size() || rest[colon] != ':') refuse("no :PORT after the host");
  } else {
    colon = rest.find(':');
    if (colon == std::string::npos) refuse("no :PORT after the host");
    e.host = rest.substr(0, colon);
    if (e.host.empty()) refuse("no host");
    // a name or an IPv4 address: letters, digits, '-' and '.', starting with a letter or digit
    if (!std::isalnum(static_cast<unsigned char>(e.host[0])) ||
        e.host.find_first_not_of(
            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-.") !=
            std::string::npos) {
      refuse("host '" + PrintableLine(e.host, 80) +
             "' is not a name or an address (letters, digits, '-' and '.')");
    }
  }
  const std::string port = rest.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) < 1 ||
      std::stoi(port) > 65535) {
    refuse("port '" + PrintableLine(port, 40) + "' is not an integer in [1, 65535]");
  }
  e.port = std::stoi(port);
  return e;
}

// the ticks a /v1/track request carries at most (a long step streams several requests)
constexpr int kTicksPerRequest = 500;
// and at most this many bytes (hrc_serve's default --max-body is 64 KiB)
constexpr size_t kMaxRequestBytes = 48 * 1024;

class RemotePolicy : public Policy {
 public:
  RemotePolicy(const std::string& url, const Endpoint& at, const std::string& token)
      : url_(url), client_(at.host, at.port), session_(SessionName()) {
    client_.set_keep_alive(true);
    client_.set_tcp_nodelay(true);  // no Nagle delay between a request's header and body
    client_.set_read_timeout(30, 0);
    client_.set_connection_timeout(5, 0);
    if (!token.empty()) headers_.emplace("Authorization", "Bearer " + token);
  }

  ~RemotePolicy() override {
    if (started_)
      client_.Post("/v1/track", headers_,
                   nlohmann::json{{"session", session_}, {"end", true}}.dump(),
                   "application/json");  // best effort: sessions also expire
  }

  void Reset(uint64_t seed) override {
    (void)seed;
    episode_started_ = false;
  }

  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override {
    (void)obs;  // the server rebuilds it from the raw values behind it
    if (!layout_checked_) CheckLayout(env.twin().config().perception.mode);
    nlohmann::json body = ActRequest(env, mask);
    if (env.twin().config().perception.mode == PerceptionMode::kTracked) {
      Stream(env);
      body["session"] = session_;
    }
    const nlohmann::json reply = Post("/v1/act", body);
    if (!reply.contains("action") || !reply["action"].is_number_integer()) {
      throw std::runtime_error("--remote " + url_ + ": the answer holds no action");
    }
    const int action = reply["action"].get<int>();
    if (action < 0 || action >= env.num_actions() || !mask[action]) {
      throw std::runtime_error("--remote " + url_ + ": the server chose invalid action " +
                               std::to_string(action));
    }
    return action;
  }

 private:
  static std::string SessionName() {
    static std::atomic<long> next{0};
    return "hrc_eval-" + std::to_string(getpid()) + "-" + std::to_string(next++);
  }

  // streams the perception since the last decision to the session (started at an episode's
  // first decision), as a cell controller streams its tracker's output
  void Stream(const Env& env) {
    const PerceptionLog& log = env.perception_log();
    const Process& process = env.twin().process();
    const int n = static_cast<int>(log.ticks.size());
    int first = 0;
    do {
      nlohmann::json body = {{"session", session_}};
      ProcessState line = last_line_;
      if (!episode_started_) {
        body["start"] = TrackStartToJson(env);
        line = env.twin().state();
      }
      // fewer ticks while the body would exceed the server's default limit (many measurements
      // per tick at a high tracker rate)
      int count = std::min(kTicksPerRequest, n - first);
      for (;;) {
        ProcessState sent = line;
        body["ticks"] = TrackTicksToJson(log, first, count, process, &sent);
        if (count == 1 || body.dump().size() <= kMaxRequestBytes) {
          line = sent;
          break;
        }
        count = (count + 1) / 2;
      }
      Post("/v1/track", body);
      last_line_ = line;
      episode_started_ = started_ = true;
      first += count;
    } while (first < n);
  }

  // the served policy must observe as this evaluation does (else every field would be refused)
  void CheckLayout(PerceptionMode mode) {
    httplib::Result res = client_.Get("/v1/health", headers_);
    const nlohmann::json health =
        res ? nlohmann::json::parse(res->body, nullptr, false) : nlohmann::json();
    Answer(res, "/v1/health", health);
    const std::string mine = ObservationLayoutName(mode);
    const std::string served = health.value("layout", "");
    if (served != mine) {
      throw std::runtime_error("--remote " + url_ + " serves a policy observing layout '" + served +
                               "', this evaluation observes '" + mine +
                               "': set perception.mode=" + served);
    }
    layout_checked_ = true;
  }

  // throws for a failed request
  void Answer(const httplib::Result& res, const char* path, const nlohmann::json& reply) const {
    if (!res) {
      throw std::runtime_error("--remote " + url_ + ": no answer (" +
                               httplib::to_string(res.error()) + ")");
    }
    if (res->status != 200) {
      const std::string what = reply.is_object() && reply.contains("error")
                                   ? reply["error"].get<std::string>()
                                   : res->body;
      throw std::runtime_error("--remote " + url_ + path + ": HTTP " + std::to_string(res->status) +
                               ": " + what);
    }
    if (!reply.is_object()) throw std::runtime_error("--remote " + url_ + ": not a JSON answer");
  }

  nlohmann::json Post(const char* path, const nlohmann::json& body) {
    httplib::Result res = client_.Post(path, headers_, body.dump(), "application/json");
    const nlohmann::json reply =
        res ? nlohmann::json::parse(res->body, nullptr, false) : nlohmann::json();
    Answer(res, path, reply);
    return reply;
  }

  std::string url_;
  httplib::Client client_;
  httplib::Headers headers_;
  std::string session_;
  bool layout_checked_ = false;   // the server observes as this evaluation does
  bool started_ = false;          // the session exists on the server
  bool episode_started_ = false;  // this episode's start has been sent
  ProcessState last_line_;        // the line state the session has
};

}  // namespace

PolicyFactory RemotePolicyFactory(const std::string& url, const std::string& token) {
  const Endpoint at = ParseUrl(url);  // a malformed URL is refused before any work
  return [url, at, token] { return std::make_unique<RemotePolicy>(url, at, token); };
}

}  // namespace hrc
