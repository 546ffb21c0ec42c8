#include "http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "hrc/base/clock.h"
#include "hrc/eval/eval.h"

namespace hrc {
namespace {

// how often a waiting connection looks whether the server is stopping, s
constexpr double kStopCheckS = 0.05;

// whether the request on this thread ran out of time (read by the error handler)
thread_local bool t_timed_out = false;

// the address of a socket's end as text
void Address(const sockaddr_storage& a, std::string& ip, int& port) {
  char text[INET6_ADDRSTRLEN] = "";
  if (a.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
    inet_ntop(AF_INET, &v4->sin_addr, text, sizeof(text));
    port = ntohs(v4->sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
    inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof(text));
    port = ntohs(v6->sin6_port);
  }
  ip = text;
}

// one client connection: its socket with a read buffer, the deadline of the request being
// read, and the listener (closed when the server stops)
class Connection : public httplib::Stream {
 public:
  Connection(socket_t sock, const HttpLimits& limits, const std::atomic<socket_t>& listener)
      : sock_(sock), limits_(limits), listener_(listener) {}

  // waits for the next request's first byte; false when the client closed the connection,
  // stayed idle past the keep-alive time or the server stops
  bool WaitForRequest() {
    if (at_ < end_) return true;
    const double until = MonotonicSeconds() + limits_.keep_alive_s;
    while (!Stopping()) {
      const double left = until - MonotonicSeconds();
      if (left <= 0) return false;
      const int ready = Poll(POLLIN, std::min(left, kStopCheckS));
      if (ready < 0) return false;
      if (ready > 0) return true;
    }
    return false;
  }

  // starts the clock of a request: it must arrive whole within the request timeout
  void StartRequest() {
    deadline_ = MonotonicSeconds() + limits_.request_timeout_s;
    t_timed_out = false;
    wrote_ = false;
  }

  // a connection runs on one thread, so the thread's flag is the connection's
  bool timed_out() const { return t_timed_out; }
  bool wrote() const { return wrote_; }

  bool is_readable() const override { return at_ < end_ || Poll(POLLIN, 0) > 0; }
  bool is_writable() const override { return Poll(POLLOUT, 0) > 0; }

  ssize_t read(char* ptr, size_t size) override {
    if (at_ == end_) {
      const ssize_t n = Fill();
      if (n <= 0) return n;
    }
    const size_t n = std::min(size, end_ - at_);
    std::memcpy(ptr, buf_ + at_, n);
    at_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    wrote_ = true;
    if (Poll(POLLOUT, limits_.write_timeout_s) <= 0) return -1;
    while (true) {
      const ssize_t n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      return n;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof(a);
    if (getpeername(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0) Address(a, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof(a);
    if (getsockname(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0) Address(a, ip, port);
  }
  socket_t socket() const override { return sock_; }

 private:
  bool Stopping() const { return listener_ == INVALID_SOCKET; }

  // > 0 ready, 0 not within `seconds`, < 0 error or hang-up without data
  int Poll(short events, double seconds) const {
    pollfd p{sock_, events, 0};
    int n;
    do {
      n = ::poll(&p, 1, static_cast<int>(std::ceil(seconds * 1000)));
    } while (n < 0 && errno == EINTR);
    if (n > 0 && (p.revents & (POLLERR | POLLNVAL))) return -1;
    return n;
  }

  // reads what has arrived into the buffer, waiting at most until the request's deadline
  ssize_t Fill() {
    while (true) {
      const double left = deadline_ - MonotonicSeconds();
      if (left <= 0) {
        t_timed_out = true;
        return -1;
      }
      if (Stopping()) return -1;
      const int ready = Poll(POLLIN, std::min(left, kStopCheckS));
      if (ready < 0) return -1;
      if (ready == 0) continue;
      const ssize_t n = ::recv(sock_, buf_, sizeof(buf_), 0);
      if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
      if (n <= 0) return n;
      at_ = 0;
      end_ = static_cast<size_t>(n);
      return n;
    }
  }

  socket_t sock_;
  const HttpLimits& limits_;
  const std::atomic<socket_t>& listener_;
  char buf_[4096];
  size_t at_ = 0, end_ = 0;
  double deadline_ = 0;
  bool wrote_ = false;
};

// a whole response with a JSON error body, for the answers given outside httplib's handlers
void WriteError(Connection& c, int status, const char* reason, const std::string& what) {
  const std::string body = nlohmann::json{{"error", what}}.dump() + "\n";
  const std::string head =
      "HTTP/1.1 " + std::to_string(status) + " " + reason +
      "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\nConnection: close\r\n\r\n";
  const std::string all = head + body;
  size_t at = 0;
  while (at < all.size()) {
    const ssize_t n = c.write(all.data() + at, all.size() - at);
    if (n <= 0) return;
    at += static_cast<size_t>(n);
  }
}

}  // namespace

ThreadPerTask::~ThreadPerTask() { shutdown(); }

void ThreadPerTask::enqueue(std::function<void()> fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  // join the finished ones
  for (auto it = tasks_.begin(); it != tasks_.end();) {
    if (it->done->load()) {
      it->thread.join();
      it = tasks_.erase(it);
    } else {
      ++it;
    }
  }
  auto done = std::make_shared<std::atomic<bool>>(false);
  std::thread thread([fn = std::move(fn), done] {
    fn();
    *done = true;
  });
  tasks_.push_back({std::move(thread), std::move(done)});
}

void ThreadPerTask::shutdown() {
  std::list<Task> tasks;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks.swap(tasks_);
  }
  for (Task& t : tasks) t.thread.join();
}

BoundedHttpServer::BoundedHttpServer(const HttpLimits& limits) : limits_(limits) {
  new_task_queue = [] { return new ThreadPerTask; };
}

bool BoundedHttpServer::RequestTimedOut() { return t_timed_out; }

std::string BoundedHttpServer::TimeoutMessage() const {
  return "request not received whole within " + FormatSignificant(limits_.request_timeout_s, 6) +
         " s of its first byte (--read-timeout)";
}

void BoundedHttpServer::WidenBacklog(int backlog) {
  // listen() on a listening socket sets its backlog anew
  if (svr_sock_ != INVALID_SOCKET) ::listen(svr_sock_, backlog);
}

bool BoundedHttpServer::process_and_close_socket(socket_t sock) {
  const int open = ++connections_;
  Connection c(sock, limits_, svr_sock_);
  bool ok = false;
  if (open > limits_.max_connections) {
    WriteError(c, 503, "Service Unavailable",
               std::to_string(limits_.max_connections) +
                   " connections are open (--max-connections); retry later");
  } else {
    ok = true;
    while (c.WaitForRequest()) {
      c.StartRequest();
      bool closed = false;
      ok = process_request(c, false, closed, nullptr);
      if (c.timed_out() && !c.wrote()) {
        WriteError(c, 408, "Request Timeout", TimeoutMessage());
      }
      if (!ok || closed || c.timed_out()) break;
    }
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  --connections_;
  return ok;
}

}  // namespace hrc
