// hrc_serve's engine: a trained scheduling policy behind HTTP/JSON, for a cell controller that
// asks what to do next (docs/serving.md). Transport-free request handling (Admit, Handle) plus a
// listener (HTTP/1.1 on Boost.Beast's parser, src/serve/http_server.h).
#ifndef HRC_SERVE_SERVER_H_
#define HRC_SERVE_SERVER_H_

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hrc/base/config.h"

namespace hrc {

struct ServerOptions {
  std::string policy;              // a checkpoint file or run folder
  std::string host = "127.0.0.1";  // binding elsewhere needs a token
  int port = 8080;                 // 0: any free port (see PolicyServer::port)
  std::string token;               // the bearer token every request must carry ("" : none)
  size_t max_body_bytes = 64 * 1024;
  size_t max_header_bytes = 16 * 1024;  // request line and header fields (else 431)
  // a request must arrive whole (line, headers and body) within this many seconds from its
  // first byte, else 408 and the connection is closed: a client that dribbles cannot hold on
  double read_timeout_s = 5;
  int threads = 8;  // requests handled at once (the handlers; connections do not count)
  // connections open at once, each on a thread of its own that waits for its client's bytes
  // (a slow client never holds a handler); one more is answered 503 and closed
  int max_connections = 256;
  double keep_alive_s = 60;  // an idle keep-alive connection is closed after this long
  // tracked mode: the cell sessions (POST /v1/track)
  int max_sessions = 64;       // live at once
  double session_ttl_s = 600;  // a session unused this long is forgotten
};

// Returns this process's resident memory in bytes (0 if unknown), as /v1/metrics reports it.
long ResidentMemoryBytes();

// One reply: HTTP status, content type, body (JSON, or Prometheus text for /v1/metrics) and any
// further header fields (Allow on a 405, WWW-Authenticate on a 401).
struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

// Returns the reply of a refused request: `status` and the body {"error": what} (one printable
// line), as every refusal of the server and its transport is answered.
HttpReply ErrorReply(int status, const std::string& what);

// Serves one policy at a time: POST /v1/act, GET /v1/schema, /v1/health, /v1/metrics,
// /v1/openapi.json, /v2/health/live, /v2/health/ready, POST /v1/reload, and in tracked mode
// POST /v1/track (a goal filter per cell session); the endpoints are one table (openapi.h).
// Thread-safe: Handle runs on the connections' threads, at most options.threads at once; a
// reload swaps the policy atomically while requests in flight finish on the old one.
class PolicyServer {
 public:
  // Loads options.policy for `config`'s perception mode (tracked mode: with the cell model of
  // env.mjcf for the filter's zones). Throws CheckpointError for a missing or damaged checkpoint
  // or one of another observation layout, and std::invalid_argument for a bad option (a public
  // host without token).
  PolicyServer(const Config& config, ServerOptions options);
  ~PolicyServer();

  // Judges a request on its headers alone, before its body is read: 401 without the token (for
  // every path and method), 404 for an unknown path, 405 (with Allow) for another method, 415
  // for a form-encoded body; nullopt lets it through. Counted in the metrics when it refuses.
  std::optional<HttpReply> Admit(const std::string& method, const std::string& path,
                                 const std::string& authorization,
                                 const std::string& content_type = "");

  // Answers one request (`authorization`: the Authorization header, "" if none); Admit first.
  HttpReply Handle(const std::string& method, const std::string& path,
                   const std::string& authorization, const std::string& body);

  // Loads `policy` (empty: the one being served, re-read from disk) and swaps it in; returns its
  // id. Throws CheckpointError (the old policy stays) if it does not load.
  std::string Reload(const std::string& policy = "");

  // Returns the id of the policy being served ("<name>@<checksum prefix>").
  std::string policy_id() const;

  // Binds options.host:port (throws std::runtime_error naming the address if it cannot), then
  // serves until Stop. Call from one thread; Stop from any (also before Listen returns). After
  // Stop, Listen returns once the requests in flight are answered (within about 0.1 s for
  // idle and still-arriving requests, which are dropped).
  void Listen();
  void Stop();

  // Returns the bound port once Listen has bound (0 before).
  int port() const;

  // Blocks until Listen has bound (or failed); returns the port (0 on failure).
  int WaitUntilListening() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hrc

#endif  // HRC_SERVE_SERVER_H_
