#include "hrc/distributed.h"

#include <torch/torch.h>

#include <chrono>
#include <cstdlib>
#include <thread>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

namespace hrc {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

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
    throw DistributedError(std::string("environment variable ") + name + "='" + text +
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

class GlooCollective : public Collective {
 public:
  GlooCollective(const ProcessGroupInfo& info, double timeout_s) : info_(info) {
    const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
    const std::string where = info.master_addr + ":" + std::to_string(info.master_port);
    try {
      c10d::TCPStoreOptions opts;
      opts.port = static_cast<uint16_t>(info.master_port);
      opts.isServer = !info.agent_store && info.rank == 0;
      opts.numWorkers =
          info.agent_store ? c10::nullopt : c10::optional<std::size_t>(info.world_size);
      opts.waitWorkers = !info.agent_store;
      opts.timeout = timeout;
      opts.multiTenant = true;
      c10::intrusive_ptr<c10d::Store> store =
          c10::make_intrusive<c10d::TCPStore>(info.master_addr, opts);
      if (info.agent_store) {
        // torchrun's static rendezvous: the agent's store, this attempt's keys
        store = c10::make_intrusive<c10d::PrefixStore>(
            "/worker/attempt_" + std::to_string(info.restart_count), store);
      }
      store_ = c10::make_intrusive<c10d::PrefixStore>("hrc", store);
      auto options = c10d::ProcessGroupGloo::Options::create(timeout);
      if (const char* iface = std::getenv("GLOO_SOCKET_IFNAME"); iface && *iface) {
        options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(iface));
      } else if (Loopback(info.master_addr)) {
        options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
      } else {
        options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
      }
      pg_ = c10::make_intrusive<c10d::ProcessGroupGloo>(
          c10::make_intrusive<c10d::PrefixStore>("gloo", store), info.rank, info.world_size,
          options);
    } catch (const std::exception& e) {
      throw DistributedError("distributed: rank " + std::to_string(info.rank) + " of " +
                             std::to_string(info.world_size) + ": the rendezvous at " + where +
                             " did not complete within " + std::to_string(int(timeout_s)) +
                             " s (distributed.timeout_s): " + FirstLine(e.what()));
    }
  }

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
    const double t0 = Now();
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
    comm_s_ += Now() - t0;
    return out;
  }

  std::string Broadcast(const std::string& bytes) override {
    const double t0 = Now();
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
    comm_s_ += Now() - t0;
    return out;
  }

  void Reduce(torch::Tensor t) {
    const double t0 = Now();
    try {
      std::vector<torch::Tensor> tensors = {t};
      c10::intrusive_ptr<c10d::Work> work = pg_->allreduce(tensors);
      work->wait();
    } catch (const std::exception& e) {
      Fail("allreduce", e);
    }
    comm_s_ += Now() - t0;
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
      const double deadline = Now() + 2.0;
      std::string silent, failed;
      for (int r = 0; r < info_.world_size; ++r) {
        if (r == info_.rank) continue;
        const std::string key = "abort/" + std::to_string(r);
        bool heard = false;
        while (!heard && Now() < deadline) {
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
        throw DistributedError(std::string("environment variable ") + name +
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
    throw DistributedError(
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
  return std::make_unique<GlooCollective>(info, timeout_s);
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
