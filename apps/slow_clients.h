// Broken HTTP clients for load tests (hrc_bench --serve-load --serve-slow, tests/hostile_test):
// connections to a loopback port that send a request one byte at a time. Loopback only, bounded
// by the lifetime of the object.
#ifndef HRC_APPS_SLOW_CLIENTS_H_
#define HRC_APPS_SLOW_CLIENTS_H_

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace hrc_app {

// `n` broken clients that send a request one byte every 100 ms on connections of their own
// (reconnecting when the server drops them), until destroyed; loopback only
class SlowClients {
 public:
  SlowClients(int port, int n) : port_(port), fds_(n, -1) {
    if (n > 0) thread_ = std::thread([this] { Run(); });
  }
  ~SlowClients() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int fd : fds_) {
      if (fd >= 0) close(fd);
    }
  }
  // Connections open after the last round of bytes, and how often the server dropped one.
  int connected() const { return connected_; }
  long drops() const { return drops_; }

 private:
  void Run() {
    const std::string request =
        "POST /v1/act HTTP/1.1\r\nHost: bench\r\nContent-Length: 100000\r\n\r\n";
    std::vector<size_t> at(fds_.size(), 0);
    while (!stop_) {
      int live = 0;
      for (size_t i = 0; i < fds_.size(); ++i) {
        if (fds_[i] < 0) {
          fds_[i] = ConnectLoopback();
          at[i] = 0;
        }
        if (fds_[i] < 0) continue;
        const char byte = request[at[i]++ % request.size()];
        if (send(fds_[i], &byte, 1, MSG_NOSIGNAL) != 1) {
          close(fds_[i]);
          fds_[i] = -1;
          ++drops_;
          continue;
        }
        ++live;
      }
      connected_ = live;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  int ConnectLoopback() const {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = htons(static_cast<uint16_t>(port_));
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      close(fd);
      return -1;
    }
    return fd;
  }
  int port_;
  std::vector<int> fds_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connected_{0};
  std::atomic<long> drops_{0};
  std::thread thread_;
};

}  // namespace hrc_app

#endif  // HRC_APPS_SLOW_CLIENTS_H_
