// Masked PPO (sb3-contrib MaskablePPO semantics) on a BatchEnv. Torch stays behind this
// interface: including this header does not include torch.
#ifndef HRC_LEARNER_PPO_H_
#define HRC_LEARNER_PPO_H_

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/env/batch_env.h"
#include "hrc/env/policy.h"

namespace hrc {

// Thrown for a missing, corrupt or mismatched checkpoint; the message names the file.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What one PPO iteration (rollout + update) measured.
struct UpdateMetrics {
  long timesteps = 0;  // total environment steps so far
  int update = 0;
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  double explained_variance = 0, learning_rate = 0;
  int epochs = 0;  // epochs run (fewer if target_kl stopped early)
  double collect_s = 0, update_s = 0;
};

// What one imitation round measured.
struct ImitationMetrics {
  int round = 0;
  long samples = 0;             // labelled rows over all rounds
  double agreement = 0;         // this round's rows where the student's most likely action, before
                                // fitting, was the teacher's
  double fitted_agreement = 0;  // the same over the last epoch's minibatches, while fitting
  double policy_loss = 0, value_loss = 0;  // of the last epoch
  double collect_s = 0, fit_s = 0;
};

class Collective;

// The trainer. Not thread-safe: called only from the learner thread. The learner owns torch's
// process-wide settings: a trainer (and reading a checkpoint) sets one torch thread, so that
// results do not depend on the machine's core count, and a trainer reseeds torch's global
// generator with its seed, under a lock, while it initializes its network (torch's modules draw
// their initialization from it); nothing else in the toolkit uses torch.
//
// Data-parallel (`group` with more than one rank, DD-PPO style): every rank runs a trainer on
// its own slice of environments, global indices [first_env, first_env + N) of the ranks' pool
// of W * N (VecEnv with the same slice), and calls every method in the same order. A global
// minibatch of config.batch_size rows is the union of each rank's batch_size / W rows; the
// ranks all-reduce their advantage moments, gradients and statistics, so the update equals one
// process's update over the union (up to float rounding), and every rank's parameters stay
// equal (they start from rank 0's). Step counts are global. Save and Load are collectives: rank 0
// alone writes, with every rank's environments in global order (one file whatever the world size
// splits), and reads, sending the file to the others.
class PpoTrainer {
 public:
  // `obs_dim` is the actor's observation; the environments' rows are obs_dim floats, plus
  // ObsDim(kOracle) for config.critic_input oracle (VecEnv::SetOracleFields).
  // `obs_layout` names the observation layout (ObservationLayoutName) for checkpoints, which
  // refuse to load under another one. Throws std::invalid_argument if config.batch_size is not
  // a multiple of the world size.
  PpoTrainer(const LearnerConfig& config, int obs_dim, int num_actions, uint64_t seed,
             const std::string& obs_layout = "oracle", Collective* group = nullptr,
             int first_env = 0);
  ~PpoTrainer();

  // Names the cell the environments model (its name and description digest; the palletizing
  // cell unless set): checkpoints record it and refuse to load for another cell.
  void SetCell(const std::string& name, const std::string& digest);

  // Collects config.n_steps steps from every environment of `env` (already Reset, or restored
  // by Load) and runs one PPO update.
  UpdateMetrics Iterate(BatchEnv* env);

  long timesteps() const;

  // Runs one imitation round (DAgger) on `env`, whose environments must have a teacher
  // (BatchEnv::teacher_action): collects config.imitation_steps steps per environment, acted by
  // the teacher in round 0 and by the student's most likely action afterwards, labels every
  // state with the teacher's action, then fits the actor to all rounds' labels (cross-entropy)
  // and the critic to their returns for config.imitation_epochs passes. Throws
  // std::invalid_argument if `env` has no teacher.
  ImitationMetrics Imitate(BatchEnv* env);

  // Ends imitation: forgets the labelled data; PPO continues from the fitted networks with a
  // fresh Adam state.
  void EndImitation();

  // Writes model, optimizer, RNG, step counts, the environments' state (none if `env` is null)
  // and the caller's `run_state` bytes to `path` atomically, inside an envelope with a checksum.
  // Throws IoError (the old file stays intact) if the file cannot be written.
  void Save(const std::string& path, const BatchEnv* env, const std::string& run_state = "") const;

  // Restores what Save wrote, including the environments if `env` is not null, and returns the
  // run state. Refuses (CheckpointError naming the file) a damaged file (checksum), another
  // shape, NaN/Inf parameters, and, with `env`, a checkpoint without environment snapshots.
  std::string Load(const std::string& path, BatchEnv* env);

  // Writes the most likely valid action for each of `n` observations (rows of obs_dim floats,
  // masks of num_actions bytes) into `actions`.
  void Predict(const float* obs, const uint8_t* mask, int n, int* actions) const;

  // Returns a hash of all network parameters' bytes (ranks compare them).
  uint64_t ParameterHash() const;

  // Returns all network parameters flattened (for tests).
  std::vector<float> Parameters() const;

  // Replaces all network parameters by `values`, flattened as Parameters() returns them (for
  // tests). Throws std::invalid_argument if the count differs.
  void SetParameters(const std::vector<float>& values);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What the update phase costs at the least: the floating-point operations of one sample in one
// epoch (forward and backward of actor and critic, counted as 2 per multiply-add of the layers,
// backward as twice the forward), and the matrix-product rate this machine reaches on the
// minibatch's shapes with the update's own Eigen kernels (GFLOP/s, one thread, measured for
// about `seconds`). Their ratio bounds the update's samples per second from above.
struct UpdateFloor {
  double flops_per_sample = 0, gemm_gflops = 0;
  double samples_per_s(int n_epochs) const {
    return gemm_gflops * 1e9 / (flops_per_sample * n_epochs);
  }
};
UpdateFloor MeasureUpdateFloor(const LearnerConfig& config, int obs_dim, int num_actions,
                               double seconds = 0.5);

// Returns a factory of policies that act with the actor of the checkpoint at `path` (a
// checkpoint file or a run folder holding checkpoint.pt): the most likely valid action, or, with
// `sample_actions`, an action drawn from the masked distribution with a random stream seeded by
// the episode's seed (so results stay reproducible). Checks the checkpoint once (checksum,
// shapes, the observation layout of `mode` and the goal filter's `leave` model, finite
// parameters); throws CheckpointError naming the file (and both layouts if they differ).
// A checkpoint trained on another cell than `cell` (the palletizing cell if null) is refused,
// naming both cells.
std::function<std::unique_ptr<Policy>()> TrainedPolicyFactory(
    const std::string& path, bool sample_actions = false,
    PerceptionMode mode = PerceptionMode::kOracle, LeaveModel leave = LeaveModel::kMean,
    std::shared_ptr<const Cell> cell = nullptr);

// One dense layer of an exported head: y = weight x + bias ([out, in] row-major, [out]),
// followed by the network's activation if `activated`.
struct ExportedLayer {
  int in = 0, out = 0;
  bool activated = true;
  std::vector<float> weight, bias;
};

// One head of an exported network: the input columns it reads (empty: the whole observation)
// and its layers.
struct ExportedHead {
  std::vector<int> columns;
  std::vector<ExportedLayer> layers;
};

// A trained checkpoint's network as plain arrays, for another framework (the Python module's
// PyTorch export): the actor's logits from an observation of `obs_dim` floats (the most likely
// action is the first largest logit among the valid ones, as TrainedPolicyFactory acts), and
// the critic where it reads only the observation (`has_critic`; false for a critic trained on
// the oracle fields, which a deployed actor lacks).
struct ExportedNetwork {
  int obs_dim = 0, num_actions = 0;
  std::string activation;  // "tanh" or "relu" (learner.activation)
  std::string layout;      // the observation layout (ObservationLayoutName)
  std::string cell;        // the cell's name
  ExportedHead actor, critic;
  bool has_critic = false;
};

// Returns the network of the checkpoint at `path` (a file or a run folder), checked as
// TrainedPolicyFactory checks it against `mode`, `leave` and `cell` (the palletizing cell if
// null). Throws CheckpointError naming the file.
ExportedNetwork ExportNetwork(const std::string& path,
                              PerceptionMode mode = PerceptionMode::kOracle,
                              LeaveModel leave = LeaveModel::kMean,
                              std::shared_ptr<const Cell> cell = nullptr);

// Returns the run state Save stored in the checkpoint at `path`, after checking its checksum.
// Throws CheckpointError.
std::string ReadCheckpointRunState(const std::string& path);

// Returns the checkpoint file for `path` (the file itself, or RUN_DIR/checkpoint.pt).
std::string CheckpointPath(const std::string& path);

}  // namespace hrc

#endif  // HRC_LEARNER_PPO_H_
