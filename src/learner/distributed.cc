#include "hrc/learner/distributed.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <glog/logging.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "hrc/base/clock.h"

namespace hrc {
namespace {

// the first line of an exception's message (c10 errors append a backtrace)
std::string FirstLine(const std::string& what) {
  std::string line = what.substr(0, what.find('\n'));
  // c10 prefixes "[/path/file.cc:123] "
  if (!line.empty() && line[0] == '[') {
    const size_t end = line.find("] ");
    if (end != std::string::npos) line = line.substr(end + 2);
  }
  return line;
}

// an integer environment variable within [lo, hi]; `fallback` if unset
int IntVariable(const char* name, int fallback, long lo, long hi) {
  const char* text = std::getenv(name);
  if (!text || !*text) return fallback;
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (*end != '\0' || v < lo || v > hi) {
    throw LaunchError(std::string("environment variable ") + name + "='" + text +
                      "': expected an integer in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

bool Loopback(const std::string& addr) {
  return addr == "localhost" || addr.rfind("127.", 0) == 0 || addr == "::1";
}

std::vector<uint8_t> ToVector(const std::string& s) { return {s.begin(), s.end()}; }
std::string ToString(const std::vector<uint8_t>& v) { return {v.begin(), v.end()}; }

// the rendezvous store and the Gloo group of a joined rank
struct Joined {
  c10::intrusive_ptr<c10d::Store> store;  // this toolkit's keys ("hrc" prefix)
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;
};

// the store's options for this rank
c10d::TCPStoreOptions StoreOptions(const ProcessGroupInfo& info, double timeout_s, bool probe) {
  c10d::TCPStoreOptions opts;
  opts.port = static_cast<uint16_t>(info.master_port);
  opts.isServer = !probe && !info.agent_store && info.rank == 0;
  opts.numWorkers =
      info.agent_store || probe ? c10::nullopt : c10::optional<std::size_t>(info.world_size);
  opts.waitWorkers = !info.agent_store && !probe;
  opts.timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  opts.multiTenant = true;
  return opts;
}

// joins (blocking, within libtorch's own timeouts): the TCPStore rendezvous, then Gloo
Joined Connect(const ProcessGroupInfo& info, double timeout_s) {
  const c10d::TCPStoreOptions opts = StoreOptions(info, timeout_s, false);
  c10::intrusive_ptr<c10d::Store> store =
      c10::make_intrusive<c10d::TCPStore>(info.master_addr, opts);
  if (info.agent_store) {
    // torchrun's static rendezvous: the agent's store, this attempt's keys
    store = c10::make_intrusive<c10d::PrefixStore>(
        "/worker/attempt_" + std::to_string(info.restart_count), store);
  }
  Joined joined;
  joined.store = c10::make_intrusive<c10d::PrefixStore>("hrc", store);
  auto options = c10d::ProcessGroupGloo::Options::create(opts.timeout);
  if (const char* iface = std::getenv("GLOO_SOCKET_IFNAME"); iface && *iface) {
    options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(iface));
  } else if (Loopback(info.master_addr)) {
    options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
  } else {
    options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
  }
  joined.pg = c10::make_intrusive<c10d::ProcessGroupGloo>(
      c10::make_intrusive<c10d::PrefixStore>("gloo", store), info.rank, info.world_size, options);
  return joined;
}

// libtorch logs through glog to stderr; while a rank joins, its lines would come before ours.
// Ranks may join on several threads at once (the tests do): the first silences, the last
// restores.
class QuietLibtorchLog {
 public:
  QuietLibtorchLog() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (joining_++ == 0) {
      level_ = FLAGS_minloglevel;
      FLAGS_minloglevel = google::GLOG_FATAL;
    }
  }
  ~QuietLibtorchLog() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (--joining_ == 0) FLAGS_minloglevel = level_;
  }

 private:
  static inline std::mutex mutex_;
  static inline int joining_ = 0;  // joins in progress
  static inline int level_ = 0;    // the level before the first of them
};

// a socket connected to host:port within `seconds`, or -1 with `why` in words
int ConnectTo(const std::string& host, int port, double seconds, std::string* why) {
  addrinfo hints{}, *found = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found) != 0 || !found) {
    *why = "the address does not resolve (MASTER_ADDR)";
    return -1;
  }
  const int fd = ::socket(found->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  int error = fd < 0 ? errno : 0;
  if (fd >= 0 && ::connect(fd, found->ai_addr, found->ai_addrlen) != 0) {
    error = errno;
    if (error == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, static_cast<int>(seconds * 1000)) <= 0) {
        error = ETIMEDOUT;
      } else {
        socklen_t len = sizeof(error);
        getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len);
      }
    }
  }
  freeaddrinfo(found);
  if (error == 0) return fd;
  if (fd >= 0) ::close(fd);
  *why = error == ECONNREFUSED
             ? "nothing listens there (rank 0 or torchrun's agent not started yet, or another "
               "MASTER_ADDR/MASTER_PORT)"
         : error == ETIMEDOUT
             ? "nothing answers there (no connection within 1 s: a wrong address or a firewall)"
             : std::string("cannot connect (") + std::strerror(error) + ")";
  return -1;
}

// what answers at host:port, in words: connects once and listens for 0.3 s (a rendezvous
// store never speaks first)
std::string WhatAnswers(const std::string& host, int port) {
  std::string why;
  const int fd = ConnectTo(host, port, 1.0, &why);
  if (fd < 0) return why;
  pollfd p{fd, POLLIN, 0};
  std::string what =
      "a program there accepts connections but does not answer as a rendezvous store (is "
      "MASTER_PORT another program's port?)";
  if (::poll(&p, 1, 300) > 0) {
    char buf[256];
    const ssize_t n = ::recv(fd, buf, sizeof(buf), 0);
    what = n > 0 ? "a program there that is not a rendezvous store sent bytes unasked (is "
                   "MASTER_PORT another program's port?)"
                 : "a program there closes connections at once (is MASTER_PORT another "
                   "program's port?)";
  }
  ::close(fd);
  return what;
}

// rank 0 hosts the store: its port must be free (libtorch would only say it failed to listen)
void CheckPortFree(const ProcessGroupInfo& info, const std::string& who, const std::string& where) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof(on));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(info.master_port));
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  const bool taken =
      ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 && errno == EADDRINUSE;
  ::close(fd);
  if (taken) {
    throw DistributedError(who + "cannot host the rendezvous at " + where + ": port " +
                           std::to_string(info.master_port) +
                           " is in use by another program on this machine (choose a free "
                           "MASTER_PORT, or torchrun --master_port)");
  }
}

// the store client of a rank that does not host the store, tried first in a child process: a
// program at the address that is not a store can make libtorch's client thread end the process
// (it reads a length from foreign bytes) or never answer. Returns true if a store answered,
// false if the client gave up early (e.g. nothing listens yet); throws by `deadline` otherwise.
bool ProbeOnce(const ProcessGroupInfo& info, double deadline, const std::string& who,
               const std::string& where, const std::string& late) {
  const pid_t pid = ::fork();
  if (pid < 0) return true;  // cannot probe: the join itself will tell
  if (pid == 0) {
    // the child: a store client that writes and reads back one key, then leaves at once
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, 2);
    try {
      c10d::TCPStore store(info.master_addr,
                           StoreOptions(info, std::max(0.1, deadline - MonotonicSeconds()), true));
      const std::string key = "hrc_probe/" + std::to_string(::getpid());
      const std::vector<uint8_t> value = ToVector("probe");
      store.set(key, value);
      const bool same = store.get(key) == value;
      store.deleteKey(key);
      ::_exit(same ? 0 : 2);
    } catch (const std::exception&) {
      ::_exit(1);
    } catch (...) {
      ::_exit(2);
    }
  }
  int status = 0;
  bool ended = false;
  while (!(ended = ::waitpid(pid, &status, WNOHANG) == pid) &&
         MonotonicSeconds() < deadline + 0.2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!ended) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  if (ended && WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  if (ended && WIFSIGNALED(status)) {
    throw DistributedError(who + "the rendezvous at " + where +
                           " failed: a program there answered with bytes that are not the "
                           "rendezvous store's protocol (is MASTER_PORT another program's port?)");
  }
  if (ended && WIFEXITED(status) && WEXITSTATUS(status) == 2) {
    throw DistributedError(who + "the rendezvous at " + where +
                           " failed: a program there does not keep what is stored in it (not a "
                           "rendezvous store; is MASTER_PORT another program's port?)");
  }
  if (ended && MonotonicSeconds() < deadline - 0.25)
    return false;  // libtorch's client gave up: again
  throw DistributedError(late + WhatAnswers(info.master_addr, info.master_port));
}

// probes until a store answers or the deadline passes (rank 0 may start later than this rank)
void ProbeStore(const ProcessGroupInfo& info, double deadline, const std::string& who,
                const std::string& where, const std::string& late) {
  while (!ProbeOnce(info, deadline, who, where, late)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

// a join that runs on a thread of its own: libtorch's waits can outlast their timeout (rank 0
// alone took twice distributed.timeout_s), so the caller waits for it only until its deadline
struct JoinAttempt {
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  Joined joined;
  std::string error;  // the first line of libtorch's message
};

class GlooCollective : public Collective {
 public:
  GlooCollective(const ProcessGroupInfo& info, Joined joined)
      : info_(info), store_(std::move(joined.store)), pg_(std::move(joined.pg)) {}

  int rank() const override { return info_.rank; }
  int world_size() const override { return info_.world_size; }
  double comm_s() const override { return comm_s_; }

  void AllReduceSum(float* data, size_t n) override {
    Reduce(torch::from_blob(data, {int64_t(n)}, torch::kFloat));
  }
  void AllReduceSum(double* data, size_t n) override {
    Reduce(torch::from_blob(data, {int64_t(n)}, torch::kDouble));
  }

  std::vector<std::string> Gather(const std::string& bytes) override {
    const double t0 = MonotonicSeconds();
    const std::string key = "gather/" + std::to_string(seq_++) + "/";
    std::vector<std::string> out;
    try {
      if (info_.rank != 0) {
        store_->set(key + std::to_string(info_.rank), ToVector(bytes));
      } else {
        out.push_back(bytes);
        for (int r = 1; r < info_.world_size; ++r) {
          out.push_back(ToString(store_->get(key + std::to_string(r))));
          store_->deleteKey(key + std::to_string(r));
        }
      }
    } catch (const std::exception& e) {
      Fail("gather", e);
    }
    comm_s_ += MonotonicSeconds() - t0;
    return out;
  }

  std::string Broadcast(const std::string& bytes) override {
    const double t0 = MonotonicSeconds();
    const std::string key = "broadcast/" + std::to_string(seq_++);
    std::string out = bytes;
    try {
      if (info_.rank == 0) {
        store_->set(key, ToVector(bytes));
      } else {
        out = ToString(store_->get(key));
        // the last reader removes the value
        if (store_->add(key + "/read", 1) == info_.world_size - 1) {
          store_->deleteKey(key);
          store_->deleteKey(key + "/read");
        }
      }
    } catch (const std::exception& e) {
      Fail("broadcast", e);
    }
    comm_s_ += MonotonicSeconds() - t0;
    return out;
  }

  void Reduce(torch::Tensor t) {
    const double t0 = MonotonicSeconds();
    try {
      std::vector<torch::Tensor> tensors = {t};
      c10::intrusive_ptr<c10d::Work> work = pg_->allreduce(tensors);
      work->wait();
    } catch (const std::exception& e) {
      Fail("allreduce", e);
    }
    comm_s_ += MonotonicSeconds() - t0;
  }

  void ReportFailure(const std::string& what) override {
    try {
      store_->setTimeout(std::chrono::milliseconds(2000));
      store_->set("abort/" + std::to_string(info_.rank), ToVector("failed: " + FirstLine(what)));
    } catch (const std::exception&) {
      // the store is gone: the others learn it from their own failing collective
    }
  }

 private:
  // names the ranks that did not take part: a rank that fails tells the others through the
  // store; whoever has not said so within a short grace is taken to have died
  [[noreturn]] void Fail(const char* op, const std::exception& e) {
    const std::string cause = FirstLine(e.what());
    std::string who;
    try {
      store_->setTimeout(std::chrono::milliseconds(2000));
      store_->set("abort/" + std::to_string(info_.rank), ToVector(cause));
      const double deadline = MonotonicSeconds() + 2.0;
      std::string silent, failed;
      for (int r = 0; r < info_.world_size; ++r) {
        if (r == info_.rank) continue;
        const std::string key = "abort/" + std::to_string(r);
        bool heard = false;
        while (!heard && MonotonicSeconds() < deadline) {
          heard = store_->check({key});
          if (!heard) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        if (!heard) {
          silent += (silent.empty() ? "rank " : ", rank ") + std::to_string(r);
          continue;
        }
        const std::string said = ToString(store_->get(key));
        if (said.rfind("failed: ", 0) == 0) {
          failed += (failed.empty() ? "" : "; ") + ("rank " + std::to_string(r) + " " + said);
        }
      }
      if (!silent.empty()) silent += " stopped answering (died, was killed or lost its connection)";
      who = failed.empty() ? silent : silent.empty() ? failed : failed + "; " + silent;
      if (who.empty()) who = "every rank reported the failure";
    } catch (const std::exception&) {
      who = info_.agent_store ? "the launcher's rendezvous store is gone"
                              : "rank 0 (which hosts the rendezvous store) is gone";
    }
    throw DistributedError("distributed: rank " + std::to_string(info_.rank) + " of " +
                           std::to_string(info_.world_size) + ": " + op + " failed: " + who + " (" +
                           cause + ")");
  }

  ProcessGroupInfo info_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg_;
  long seq_ = 0;
  double comm_s_ = 0;
};

}  // namespace

ProcessGroupInfo ProcessGroupFromEnvironment() {
  ProcessGroupInfo info;
  const char* world = std::getenv("WORLD_SIZE");
  if (!world || !*world) {
    for (const char* name : {"RANK", "LOCAL_RANK"}) {
      if (const char* v = std::getenv(name); v && *v) {
        throw LaunchError(std::string("environment variable ") + name +
                          " is set but WORLD_SIZE is not; set both (torchrun does)");
      }
    }
    return info;
  }
  info.present = true;
  info.world_size = IntVariable("WORLD_SIZE", 1, 1, 65536);
  info.rank = IntVariable("RANK", 0, 0, info.world_size - 1);
  info.local_world_size = IntVariable("LOCAL_WORLD_SIZE", 1, 1, info.world_size);
  info.local_rank = IntVariable("LOCAL_RANK", 0, 0, info.local_world_size - 1);
  info.master_port = IntVariable("MASTER_PORT", 29500, 1, 65535);
  if (const char* addr = std::getenv("MASTER_ADDR"); addr && *addr) {
    info.master_addr = addr;
  } else if (info.world_size > 1) {
    throw LaunchError(
        "environment variable MASTER_ADDR is not set: the address of rank 0's machine is "
        "needed when WORLD_SIZE > 1");
  }
  if (const char* agent = std::getenv("TORCHELASTIC_USE_AGENT_STORE")) {
    info.agent_store = std::string(agent) == "True";
  }
  info.restart_count = IntVariable("TORCHELASTIC_RESTART_COUNT", 0, 0, 1 << 30);
  return info;
}

std::unique_ptr<Collective> JoinProcessGroup(const ProcessGroupInfo& info, double timeout_s) {
  const std::string where = info.master_addr + ":" + std::to_string(info.master_port);
  const std::string who = "distributed: rank " + std::to_string(info.rank) + " of " +
                          std::to_string(info.world_size) + ": ";
  const std::string late = who + "the rendezvous at " + where + " did not complete within " +
                           std::to_string(int(timeout_s)) + " s (distributed.timeout_s): ";
  const double deadline = MonotonicSeconds() + timeout_s;
  QuietLibtorchLog quiet;
  const bool hosts_store = !info.agent_store && info.rank == 0;
  if (hosts_store) {
    CheckPortFree(info, who, where);
  } else {
    ProbeStore(info, deadline, who, where, late);
  }
  auto attempt = std::make_shared<JoinAttempt>();
  const double left = std::max(0.5, deadline - MonotonicSeconds());
  std::thread([attempt, info, left] {
    Joined joined;
    std::string error;
    try {
      joined = Connect(info, left);
    } catch (const std::exception& e) {
      error = FirstLine(e.what());
      if (error.empty()) error = "failed";
    }
    std::lock_guard<std::mutex> lock(attempt->mutex);
    attempt->joined = std::move(joined);
    attempt->error = std::move(error);
    attempt->done = true;
    attempt->done_cv.notify_all();
  }).detach();
  std::unique_lock<std::mutex> lock(attempt->mutex);
  const auto wait = std::chrono::milliseconds(static_cast<int64_t>((left + 0.5) * 1000));
  if (!attempt->done_cv.wait_for(lock, wait, [&] { return attempt->done; })) {
    // left behind: the thread ends with libtorch's own timeout
    throw DistributedError(
        late + (hosts_store ? "not every rank joined (" + std::to_string(info.world_size - 1) +
                                  " others expected, started with MASTER_ADDR/MASTER_PORT "
                                  "pointing here)"
                            : WhatAnswers(info.master_addr, info.master_port)));
  }
  if (!attempt->error.empty()) throw DistributedError(late + attempt->error);
  return std::make_unique<GlooCollective>(info, std::move(attempt->joined));
}

std::string FromRankZero(Collective& group, const std::function<std::string()>& produce) {
  // the first byte says whether rank 0 succeeded; the rest is the value or the message
  if (group.rank() != 0) {
    const std::string got = group.Broadcast("");
    if (!got.empty() && got[0] == 1) return got.substr(1);
    throw DistributedError("distributed: rank " + std::to_string(group.rank()) +
                           ": rank 0 stopped the run: " + got.substr(got.empty() ? 0 : 1));
  }
  std::string value;
  try {
    value = produce();
  } catch (const std::exception& e) {
    group.Broadcast(std::string(1, '\0') + FirstLine(e.what()));
    throw;
  }
  group.Broadcast(std::string(1, '\1') + value);
  return value;
}

}  // namespace hrc
