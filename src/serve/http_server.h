// hrc_serve's HTTP/1.1 transport (internal to hrc_service): Boost.Beast's request parser on our
// own sockets, each connection on a thread of its own (up to a limit). A request is judged on its
// headers before any body byte is read (token, path, method, framing, declared length), its body
// is limited as it streams however it is framed, and it must arrive whole within a deadline from
// its first byte. One malformed request gets one answer and the connection closes (RFC 9112).
// docs/DESIGN.md says why Beast and not cpp-httplib, which the clients still use.
#ifndef HRC_SERVE_HTTP_SERVER_H_
#define HRC_SERVE_HTTP_SERVER_H_

#include <atomic>
#include <cstddef>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "hrc/serve/server.h"

namespace hrc {

struct HttpLimits {
  double request_timeout_s = 5;        // from a request's first byte to its last
  double write_timeout_s = 5;          // per write of the response
  double keep_alive_s = 60;            // an idle connection is closed after this long
  int max_connections = 256;           // one more is answered 503 and closed
  size_t max_body_bytes = 64 << 10;    // a longer body is answered 413 (declared or streamed)
  size_t max_header_bytes = 16 << 10;  // request line and header fields; longer: 431
};

// What the transport knows of a request once its headers are in.
struct HttpRequestHead {
  std::string method;         // as sent ("POST")
  std::string path;           // the target's path, without query ("/v1/act")
  std::string authorization;  // the Authorization field ("" if none)
  std::string content_type;   // the Content-Type field ("" if none)
  bool has_body = false;      // a Content-Length over 0 or a chunked body follows
};

// What the server does with requests. All three are called on the connections' threads, at
// once for different connections: they must be thread-safe.
struct HttpHandlers {
  // On the headers, before any body byte is read: a reply refuses the request (its body is then
  // never read), nullopt lets it through.
  std::function<std::optional<HttpReply>(const HttpRequestHead&)> admit;
  // A request admitted and read whole.
  std::function<HttpReply(const HttpRequestHead&, const std::string& body)> handle;
  // Told of each answer the transport gave itself (400, 408, 411, 413, 431, 501, 503), with the
  // path when the request line was read ("" otherwise), for the metrics.
  std::function<void(const std::string& path, int status)> refused;
};

// Runs every task on a thread of its own; shutdown joins them all. Thread-safe.
class ThreadPerTask {
 public:
  ~ThreadPerTask();
  void Enqueue(std::function<void()> fn);
  void Shutdown();

 private:
  struct Task {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::mutex mutex_;
  std::list<Task> tasks_;
};

// An HTTP/1.1 server on one listening socket. Bind, then Serve on one thread until Stop (from any
// thread, also before Serve is called).
class HttpServer {
 public:
  HttpServer(const HttpLimits& limits, HttpHandlers handlers);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds `host`:`port` (0: any free port) with a backlog of max(64, max_connections); returns
  // the bound port. Throws std::runtime_error naming the address if it cannot.
  int Bind(const std::string& host, int port);

  // Accepts connections until Stop, then returns once every connection's thread has ended:
  // idle and still-arriving requests are dropped within about 0.1 s, requests being handled
  // are answered first.
  void Serve();

  // Makes Serve return (thread-safe, idempotent).
  void Stop();

  // Connections open now.
  int connections() const { return connections_.load(); }

 private:
  void ServeConnection(int fd);

  HttpLimits limits_;
  HttpHandlers handlers_;
  int listener_ = -1;
  std::atomic<bool> stopping_{false};
  std::atomic<int> connections_{0};
  ThreadPerTask tasks_;
};

}  // namespace hrc

#endif  // HRC_SERVE_HTTP_SERVER_H_
