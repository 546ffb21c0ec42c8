// Data-parallel training across processes and machines on PyTorch's distributed runtime (c10d:
// a TCPStore rendezvous and a Gloo process group), in the style of DD-PPO: every rank steps its
// own environments, the ranks all-reduce gradients before each optimizer step. Torch stays
// behind this interface: including this header does not include torch.
#ifndef HRC_LEARNER_DISTRIBUTED_H_
#define HRC_LEARNER_DISTRIBUTED_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace hrc {

// Thrown when the process group cannot be joined or a collective fails (a rank died, stopped
// answering or reported an error). The message is one line naming the rank and the cause.
class DistributedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown for a malformed or inconsistent launch variable (WORLD_SIZE=two, RANK >= WORLD_SIZE, a
// port out of range): bad input, nothing was attempted.
class LaunchError : public DistributedError {
 public:
  using DistributedError::DistributedError;
};

// Where this process stands in a distributed run, as torchrun (or the user) describes it in the
// environment: RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT, and
// TORCHELASTIC_USE_AGENT_STORE / TORCHELASTIC_RESTART_COUNT (under torchrun's static rendezvous
// the launcher hosts the store; otherwise rank 0 does).
struct ProcessGroupInfo {
  bool present = false;  // WORLD_SIZE is set
  int rank = 0, world_size = 1, local_rank = 0, local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool agent_store = false;  // the launcher's agent hosts the store
  int restart_count = 0;
};

// Reads the process group's description from the environment. Without WORLD_SIZE, returns a
// single-process description (present = false). Throws LaunchError naming the variable and its
// accepted values for a malformed or inconsistent one (e.g. RANK outside [0, WORLD_SIZE)).
ProcessGroupInfo ProcessGroupFromEnvironment();

// The collectives the learner needs. Every rank must call the same collectives in the same
// order with the same sizes. Not thread-safe: called only from the learner thread.
class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int world_size() const = 0;

  // Sums `n` values elementwise over all ranks, in place (every rank ends with the same sums,
  // bit for bit). Throws DistributedError.
  virtual void AllReduceSum(float* data, size_t n) = 0;
  virtual void AllReduceSum(double* data, size_t n) = 0;

  // Returns, on rank 0, every rank's `bytes` in rank order; on other ranks an empty vector.
  virtual std::vector<std::string> Gather(const std::string& bytes) = 0;

  // Returns rank 0's `bytes` on every rank (other ranks' arguments are ignored).
  virtual std::string Broadcast(const std::string& bytes) = 0;

  // Tells the other ranks that this one stops because of `what` (they name it when their next
  // collective fails). Never throws.
  virtual void ReportFailure(const std::string& what) = 0;

  // Seconds spent inside collectives so far.
  virtual double comm_s() const = 0;
};

// Joins the process group `info` describes (TCPStore rendezvous, then a Gloo group over TCP)
// within `timeout_s` (plus at most kJoinMarginS), which also bounds every later collective: a
// rank that dies or stops answering ends the others' collectives with a DistributedError naming
// it. Throws DistributedError, one line naming the address and what answered there, if the
// rendezvous does not complete in time, its port is taken by another program (rank 0), or what
// listens there is no rendezvous store (a program that sends other bytes or never answers:
// probed first by a store client in a child process, since such bytes make libtorch's client
// thread end the process). libtorch's own log lines are silenced while it joins.
constexpr double kJoinMarginS = 2;
std::unique_ptr<Collective> JoinProcessGroup(const ProcessGroupInfo& info, double timeout_s);

// Runs `produce` on rank 0 and returns its result on every rank (a collective). If `produce`
// throws on rank 0, the exception propagates there and the other ranks throw DistributedError
// quoting its message, so that a refusal on rank 0 (a bad run folder, a damaged checkpoint)
// ends every rank at once.
std::string FromRankZero(Collective& group, const std::function<std::string()>& produce);

}  // namespace hrc

#endif  // HRC_LEARNER_DISTRIBUTED_H_
