// A training run: vectorized environments, Masked PPO, run folder with config, metrics,
// checkpoints and a final evaluation against the baselines.
#ifndef HRC_LEARNER_TRAIN_H_
#define HRC_LEARNER_TRAIN_H_

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/env/policy.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/distributed.h"

namespace hrc {

// Thrown when a run folder cannot be used as asked: it holds another run (and no --force), it is
// not a run folder, its config was edited since the checkpoint, or the step budget is below the
// steps already made. The message names the folder or file and what to do.
class RunFolderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrainOptions {
  // config, envs and seed of a new run; a resumed run uses the ones stored in its checkpoint
  Config config;
  int envs = 8;
  uint64_t seed = 0;
  int threads = 0;  // 0: all cores (results do not depend on it)
  long steps = 0;   // total environment steps; 0: config learner.total_steps (resume: the run's)
  std::string out_dir = "runs/latest";
  bool resume = false;   // continue the run in out_dir from its checkpoint
  bool force = false;    // a new run may replace the run files already in out_dir
  bool evaluate = true;  // evaluate against the baselines at the end
  bool progress = true;  // live progress line on stderr
  // the teacher of learner.imitation_rounds (a new run only; made per environment)
  PolicyFactory teacher;
  // data-parallel training (null: one process): every rank calls Train with the same options
  // and steps `envs` environments of its own; rank 0 alone touches the run folder (config,
  // metrics of all ranks' episodes, checkpoints, evaluation), the others only compute. A rank's
  // error ends every rank (DistributedError on the others)
  Collective* group = nullptr;
};

struct TrainResult {
  std::string run_dir;
  long timesteps = 0;
  double wall_s = 0, collect_s = 0, update_s = 0, imitation_s = 0;
  double comm_s = 0;  // data-parallel: seconds in collectives (all-reduce, gather)
  int rank = 0, world_size = 1;
  std::vector<EvalResult> evaluation;  // trained policy first, then the baselines
  // the run folder's lock, held until the result is destroyed so the caller can finish writing
  // into the folder (e.g. plots)
  std::shared_ptr<FileLock> lock;
};

// Runs (or resumes) a training run in its own, locked run folder. Throws ConfigError,
// ModelError, CheckpointError, RunFolderError, BusyError (folder locked by another process),
// IoError or, data-parallel, DistributedError.
TrainResult Train(const TrainOptions& options);

}  // namespace hrc

#endif  // HRC_LEARNER_TRAIN_H_
