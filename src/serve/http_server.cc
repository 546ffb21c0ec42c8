#include "http_server.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
// Beast 1.74's parser returns boost::optional values that GCC 12 calls maybe-uninitialized when
// it inlines them under the sanitizers' flags (a false positive inside Boost's headers)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/asio/buffer.hpp>
#include <boost/asio/error.hpp>
#include <boost/beast/core/error.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/string.hpp>
#include <boost/beast/http.hpp>
#pragma GCC diagnostic pop
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "hrc/base/clock.h"
#include "hrc/base/text.h"
#include "hrc/eval/eval.h"

namespace hrc {
namespace {

namespace beast = boost::beast;
namespace http = boost::beast::http;
using ErrorCode = boost::system::error_code;

// how often a waiting connection looks whether the server is stopping, s
constexpr double kStopCheckS = 0.05;
// bytes read from a socket at once (the read buffer holds the headers and this much more)
constexpr size_t kReadChunk = 16 << 10;
// after an answer that ends a connection early, how long (s) and how much (bytes) of what the
// client still sends is read and dropped, so that closing does not reset the connection before
// the client has read the answer
constexpr double kLingerS = 0.5;
constexpr size_t kLingerBytes = 1 << 20;
// iovecs a write takes at once
constexpr int kMaxIov = 16;

// a client socket as a Beast SyncReadStream/SyncWriteStream: each read waits at most until the
// request's deadline and stops when the server does; each write waits at most the write timeout
class SocketStream {
 public:
  SocketStream(int fd, const HttpLimits& limits, const std::atomic<bool>& stopping)
      : fd_(fd), limits_(limits), stopping_(stopping) {}

  // waits for the next request's first byte (`buffered`: bytes of it were read with the last
  // request); false when the client closed, stayed idle past the keep-alive time or the server
  // stops
  bool WaitForRequest(bool buffered) const {
    if (buffered) return !stopping_;
    const double until = MonotonicSeconds() + limits_.keep_alive_s;
    while (!stopping_) {
      const double left = until - MonotonicSeconds();
      if (left <= 0) return false;
      const int ready = Poll(POLLIN, std::min(left, kStopCheckS));
      if (ready < 0) return false;
      if (ready > 0) return true;
    }
    return false;
  }

  // starts the clock of a request: it must arrive whole within the request timeout
  void StartRequest() { deadline_ = MonotonicSeconds() + limits_.request_timeout_s; }

  bool stopping() const { return stopping_; }

  template <class Buffers>
  size_t read_some(const Buffers& buffers, ErrorCode& ec) {
    ec = {};
    auto it = boost::asio::buffer_sequence_begin(buffers);
    const auto end = boost::asio::buffer_sequence_end(buffers);
    for (; it != end && boost::asio::buffer_size(*it) == 0; ++it) {
    }
    if (it == end) return 0;
    const boost::asio::mutable_buffer b = *it;
    while (true) {
      const double left = deadline_ - MonotonicSeconds();
      if (left <= 0) {
        ec = beast::error::timeout;
        return 0;
      }
      if (stopping_) {
        ec = boost::asio::error::operation_aborted;
        return 0;
      }
      const int ready = Poll(POLLIN, std::min(left, kStopCheckS));
      if (ready < 0) {
        ec = boost::asio::error::connection_reset;
        return 0;
      }
      if (ready == 0) continue;
      const ssize_t n = ::recv(fd_, b.data(), b.size(), 0);
      if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
      if (n < 0) {
        ec = ErrorCode(errno, boost::system::system_category());
        return 0;
      }
      if (n == 0) {
        ec = boost::asio::error::eof;
        return 0;
      }
      return static_cast<size_t>(n);
    }
  }

  template <class Buffers>
  size_t read_some(const Buffers& buffers) {
    ErrorCode ec;
    const size_t n = read_some(buffers, ec);
    if (ec) throw boost::system::system_error(ec);
    return n;
  }

  template <class Buffers>
  size_t write_some(const Buffers& buffers, ErrorCode& ec) {
    ec = {};
    iovec iov[kMaxIov];
    int count = 0;
    for (auto it = boost::asio::buffer_sequence_begin(buffers);
         it != boost::asio::buffer_sequence_end(buffers) && count < kMaxIov; ++it) {
      const boost::asio::const_buffer b = *it;
      if (b.size() == 0) continue;
      iov[count].iov_base = const_cast<void*>(b.data());
      iov[count].iov_len = b.size();
      ++count;
    }
    if (count == 0) return 0;
    if (Poll(POLLOUT, limits_.write_timeout_s) <= 0) {
      ec = beast::error::timeout;
      return 0;
    }
    msghdr msg{};
    msg.msg_iov = iov;
    msg.msg_iovlen = static_cast<size_t>(count);
    while (true) {
      const ssize_t n = ::sendmsg(fd_, &msg, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        ec = ErrorCode(errno, boost::system::system_category());
        return 0;
      }
      return static_cast<size_t>(n);
    }
  }

  template <class Buffers>
  size_t write_some(const Buffers& buffers) {
    ErrorCode ec;
    const size_t n = write_some(buffers, ec);
    if (ec) throw boost::system::system_error(ec);
    return n;
  }

  // writes all of `bytes` (false if the client is gone or does not read)
  bool WriteAll(const std::string& bytes) {
    ErrorCode ec;
    boost::asio::write(*this, boost::asio::buffer(bytes), ec);
    return !ec;
  }

  // ends a connection whose request was not read whole: stops sending, then reads and drops
  // what the client still sends for a moment, so that its reading of the answer is not cut
  void LingeringClose() {
    ::shutdown(fd_, SHUT_WR);
    const double until = MonotonicSeconds() + kLingerS;
    char sink[4096];
    size_t dropped = 0;
    while (dropped < kLingerBytes && !stopping_) {
      const double left = until - MonotonicSeconds();
      if (left <= 0 || Poll(POLLIN, std::min(left, kStopCheckS)) < 0) break;
      const ssize_t n = ::recv(fd_, sink, sizeof(sink), MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) break;
      if (n > 0) dropped += static_cast<size_t>(n);
    }
  }

 private:
  // > 0 ready, 0 not within `seconds`, < 0 error or hang-up without data
  int Poll(short events, double seconds) const {
    pollfd p{fd_, events, 0};
    int n;
    do {
      n = ::poll(&p, 1, static_cast<int>(std::ceil(seconds * 1000)));
    } while (n < 0 && errno == EINTR);
    if (n > 0 && (p.revents & (POLLERR | POLLNVAL))) return -1;
    if (n > 0 && (p.revents & POLLHUP) && !(p.revents & POLLIN)) return -1;
    return n;
  }

  int fd_;
  const HttpLimits& limits_;
  const std::atomic<bool>& stopping_;
  double deadline_ = 0;
};

// an answer the transport gives itself
struct Refusal {
  int status = 400;
  std::string what;
};

std::string Bytes(size_t n) { return std::to_string(n) + " bytes"; }

// the answer to a request that Beast's parser refused (`body`: while reading the body)
Refusal FromParseError(const ErrorCode& ec, const HttpLimits& limits, bool body) {
  if (ec == beast::error::timeout) {
    return {408, "request not received whole within " +
                     FormatSignificant(limits.request_timeout_s, 6) +
                     " s of its first byte (--read-timeout)"};
  }
  if (ec == http::error::header_limit || (!body && ec == http::error::buffer_overflow)) {
    return {431,
            "request line and header fields over the limit of " + Bytes(limits.max_header_bytes)};
  }
  if (ec == http::error::body_limit) {
    return {413, "body over the limit of " + Bytes(limits.max_body_bytes) + " (--max-body)"};
  }
  if (ec == http::error::bad_content_length) {
    return {400,
            "malformed framing: Content-Length must be one decimal number of bytes (no sign, "
            "below 2^64), given once, and not beside Transfer-Encoding"};
  }
  if (ec == http::error::bad_transfer_encoding) {
    return {400,
            "conflicting framing: Transfer-Encoding given twice or beside Content-Length "
            "(RFC 9112, section 6.3)"};
  }
  if (ec == http::error::bad_chunk || ec == http::error::bad_chunk_extension) {
    return {400, "malformed chunked body: a chunk size must be hexadecimal digits"};
  }
  if (ec == http::error::bad_method || ec == http::error::bad_target ||
      ec == http::error::bad_version) {
    return {400, "malformed request line (expected METHOD /path HTTP/1.1): " + ec.message()};
  }
  return {400, "malformed request: " + ec.message()};
}

// the path of a request target (origin form "/p?q" or absolute form "http://host/p?q")
std::string PathOf(beast::string_view target) {
  std::string t(target);
  for (const char* scheme : {"http://", "https://"}) {
    if (t.size() >= std::strlen(scheme) &&
        beast::iequals(t.substr(0, std::strlen(scheme)), scheme)) {
      const size_t slash = t.find('/', std::strlen(scheme));
      t = slash == std::string::npos ? "/" : t.substr(slash);
      break;
    }
  }
  const size_t query = t.find_first_of("?#");
  return query == std::string::npos ? t : t.substr(0, query);
}

// the framing rules of RFC 9112 that Beast leaves to the server; "" if the headers hold
Refusal CheckFraming(const http::request_parser<http::string_body>& parser) {
  const auto& req = parser.get();
  const auto lengths = req.equal_range(http::field::content_length);
  const long n_lengths = std::distance(lengths.first, lengths.second);
  if (n_lengths > 1) {
    return {400, "conflicting framing: Content-Length given " + std::to_string(n_lengths) +
                     " times (RFC 9112, section 6.3)"};
  }
  if (n_lengths == 1 && lengths.first->value().find(',') != beast::string_view::npos) {
    return {400, "conflicting framing: Content-Length given as a list (RFC 9112, section 6.3)"};
  }
  const auto codings = req.equal_range(http::field::transfer_encoding);
  const long n_codings = std::distance(codings.first, codings.second);
  if (n_codings > 0) {
    if (n_codings > 1 || !parser.chunked()) {
      return {400,
              "malformed framing: Transfer-Encoding must end in chunked (RFC 9112, section 6.1)"};
    }
    if (!beast::iequals(TrimBlanks(std::string(codings.first->value())), "chunked")) {
      return {501, "Transfer-Encoding '" +
                       PrintableLine(TrimBlanks(std::string(codings.first->value()))) +
                       "': only chunked is implemented"};
    }
  }
  if (req.version() == 11 && req.count(http::field::host) != 1) {
    return {400, "an HTTP/1.1 request needs exactly one Host field (RFC 9112, section 3.2)"};
  }
  if (req.version() != 11 && req.version() != 10) {
    return {505, "HTTP version not supported (HTTP/1.1 or HTTP/1.0)"};
  }
  return {0, ""};
}

// the methods that carry a body here, without which a request is 411
bool NeedsLength(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH";
}

// writes `reply` as a whole HTTP/1.1 response (`keep`: the connection stays open); false if it
// could not be written
bool WriteReply(SocketStream& s, HttpReply reply, bool keep) {
  http::response<http::string_body> res;
  res.version(11);
  res.result(static_cast<unsigned>(reply.status));
  res.set(http::field::content_type, reply.content_type);
  for (const auto& [name, value] : reply.headers) res.set(name, value);
  res.body() = std::move(reply.body);
  res.keep_alive(keep);
  res.prepare_payload();
  ErrorCode ec;
  http::write(s, res, ec);
  return !ec;
}

}  // namespace

ThreadPerTask::~ThreadPerTask() { Shutdown(); }

void ThreadPerTask::Enqueue(std::function<void()> fn) {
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

void ThreadPerTask::Shutdown() {
  std::list<Task> tasks;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks.swap(tasks_);
  }
  for (Task& t : tasks) t.thread.join();
}

HttpServer::HttpServer(const HttpLimits& limits, HttpHandlers handlers)
    : limits_(limits), handlers_(std::move(handlers)) {}

HttpServer::~HttpServer() {
  Stop();
  tasks_.Shutdown();
  if (listener_ >= 0) ::close(listener_);
}

int HttpServer::Bind(const std::string& host, int port) {
  const std::string where = host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found) != 0) {
    throw std::runtime_error(where + ": cannot listen (not an address of this machine)");
  }
  int fd = -1;
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    const int yes = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 ||
        ::listen(fd, std::max(64, limits_.max_connections)) != 0) {
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(found);
  if (fd < 0) {
    throw std::runtime_error(where + ": cannot listen (address in use or not available)");
  }
  sockaddr_storage bound{};
  socklen_t len = sizeof(bound);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  listener_ = fd;
  if (bound.ss_family == AF_INET6) {
    return ntohs(reinterpret_cast<const sockaddr_in6*>(&bound)->sin6_port);
  }
  return ntohs(reinterpret_cast<const sockaddr_in*>(&bound)->sin_port);
}

void HttpServer::Stop() { stopping_ = true; }

void HttpServer::Serve() {
  if (listener_ < 0) throw std::logic_error("HttpServer::Serve before Bind");
  while (!stopping_) {
    pollfd p{listener_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(kStopCheckS * 1000));
    if (ready <= 0) continue;
    const int fd = ::accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) {
      // out of descriptors or an aborted handshake: wait a moment rather than spin
      if (errno != EINTR && errno != EAGAIN) ::poll(nullptr, 0, 10);
      continue;
    }
    const int yes = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    try {
      tasks_.Enqueue([this, fd] { ServeConnection(fd); });
    } catch (const std::system_error&) {
      ::close(fd);  // no thread to be had: the client sees the connection close
    }
  }
  tasks_.Shutdown();
  ::close(listener_);
  listener_ = -1;
}

void HttpServer::ServeConnection(int fd) {
  const int open = ++connections_;
  SocketStream s(fd, limits_, stopping_);
  // answers what the transport refuses itself, then ends the connection
  auto refuse = [&](const std::string& path, const Refusal& r) {
    handlers_.refused(path, r.status);
    WriteReply(s, ErrorReply(r.status, r.what), false);
    s.LingeringClose();
  };
  if (open > limits_.max_connections) {
    s.StartRequest();
    refuse("", {503, std::to_string(limits_.max_connections) +
                         " connections are open (--max-connections); retry later"});
  } else {
    // the headers and one read more: a longer header is 431 before it is buffered
    beast::flat_buffer buffer(limits_.max_header_bytes + kReadChunk);
    while (s.WaitForRequest(buffer.size() > 0)) {
      s.StartRequest();
      http::request_parser<http::string_body> parser;
      parser.header_limit(static_cast<std::uint32_t>(limits_.max_header_bytes));
      // judged on the headers, then limited as it streams (not boost::none: Beast 1.74 compares
      // a declared length with it as an optional, and every length is "over" none)
      parser.body_limit(std::numeric_limits<std::uint64_t>::max());
      ErrorCode ec;
      http::read_header(s, buffer, parser, ec);
      if (ec == http::error::end_of_stream || ec == boost::asio::error::operation_aborted ||
          ec == boost::asio::error::connection_reset || s.stopping()) {
        break;  // closed between requests, or the server stops
      }
      if (ec) {
        refuse("", FromParseError(ec, limits_, false));
        break;
      }
      HttpRequestHead head;
      const auto& req = parser.get();
      head.method = std::string(req.method_string());
      head.path = PathOf(req.target());
      head.authorization = std::string(req[http::field::authorization]);
      head.content_type = std::string(req[http::field::content_type]);
      // the declared length, which Beast has checked is one decimal number below 2^64 (read
      // here rather than through its boost::optional, which GCC 12 calls maybe-uninitialized)
      const bool has_length = req.count(http::field::content_length) > 0;
      uint64_t length = 0;
      if (has_length) {
        const beast::string_view v = req[http::field::content_length];
        std::from_chars(v.data(), v.data() + v.size(), length);
      }
      head.has_body = parser.chunked() || length > 0;
      if (const Refusal bad = CheckFraming(parser); bad.status != 0) {
        refuse(head.path, bad);
        break;
      }
      // token, path, method and type: on the headers, the body unread
      if (std::optional<HttpReply> no = handlers_.admit(head)) {
        const bool keep = !head.has_body && req.keep_alive();
        const bool wrote = WriteReply(s, std::move(*no), keep);
        if (keep && wrote) continue;
        s.LingeringClose();
        break;
      }
      if (NeedsLength(head.method) && !parser.chunked() && !has_length) {
        refuse(head.path, {411, head.method + " " + head.path +
                                    ": needs a Content-Length or Transfer-Encoding: chunked"});
        break;
      }
      if (length > limits_.max_body_bytes) {
        refuse(head.path, {413, "body over the limit of " + Bytes(limits_.max_body_bytes) +
                                    " (--max-body): Content-Length " + std::to_string(length)});
        break;
      }
      if (head.has_body && beast::iequals(req[http::field::expect], "100-continue")) {
        if (!s.WriteAll("HTTP/1.1 100 Continue\r\n\r\n")) break;
      }
      parser.body_limit(limits_.max_body_bytes);
      http::read(s, buffer, parser, ec);
      if (ec == http::error::partial_message || ec == boost::asio::error::eof ||
          ec == boost::asio::error::operation_aborted ||
          ec == boost::asio::error::connection_reset) {
        break;  // the client went away mid-body, or the server stops
      }
      if (ec) {
        refuse(head.path, FromParseError(ec, limits_, true));
        break;
      }
      const bool keep = parser.get().keep_alive();
      HttpReply reply = handlers_.handle(head, parser.get().body());
      if (!WriteReply(s, std::move(reply), keep && !s.stopping()) || !keep) break;
    }
  }
  ::shutdown(fd, SHUT_RDWR);
  ::close(fd);
  --connections_;
}

}  // namespace hrc
