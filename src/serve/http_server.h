// cpp-httplib's server with our own connection handling (internal to hrc_service): each
// connection on a thread of its own (up to a limit), a bound on the time a whole request may take
// to arrive, and a prompt stop. cpp-httplib 0.11 gives each connection one of a fixed pool of
// threads for the connection's whole life, and its read timeout applies to each read: a dozen
// clients sending a byte a second held every worker, and health checks waited 38 s.
#ifndef HRC_SERVE_HTTP_SERVER_H_
#define HRC_SERVE_HTTP_SERVER_H_

#include <httplib.h>

#include <atomic>
#include <cstddef>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace hrc {

struct HttpLimits {
  double request_timeout_s = 5;  // from a request's first byte to its last
  double write_timeout_s = 5;    // per write of the response
  double keep_alive_s = 60;      // an idle connection is closed after this long
  int max_connections = 256;     // one more is answered 503 and closed
};

// Runs every task on a thread of its own; shutdown joins them all. Thread-safe.
class ThreadPerTask : public httplib::TaskQueue {
 public:
  ~ThreadPerTask() override;
  void enqueue(std::function<void()> fn) override;
  void shutdown() override;

 private:
  struct Task {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::mutex mutex_;
  std::list<Task> tasks_;
};

// An httplib::Server whose connections follow HttpLimits. Install it with
// `server.new_task_queue = [] { return new ThreadPerTask; }` (done by the constructor).
class BoundedHttpServer : public httplib::Server {
 public:
  explicit BoundedHttpServer(const HttpLimits& limits);

  // Whether the request being handled on the calling thread ran out of its time to arrive
  // (for the error handler: 408 instead of httplib's 400).
  static bool RequestTimedOut();

  // The error line of a request that ran out of its time to arrive.
  std::string TimeoutMessage() const;

  // Connections open now.
  int connections() const { return connections_.load(); }

  // Lets `backlog` connections wait for accept (call after binding): Debian's cpp-httplib
  // listens with a backlog of 5, and a burst of connects beyond it waits for SYN retransmits.
  void WidenBacklog(int backlog);

 private:
  bool process_and_close_socket(socket_t sock) override;

  HttpLimits limits_;
  std::atomic<int> connections_{0};
};

}  // namespace hrc

#endif  // HRC_SERVE_HTTP_SERVER_H_
