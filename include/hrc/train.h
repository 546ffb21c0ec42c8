// A training run: vectorized environments, Masked PPO, run folder with config, metrics,
// checkpoints and a final evaluation against the baselines.
#ifndef HRC_TRAIN_H_
#define HRC_TRAIN_H_

#include <string>
#include <vector>

#include "hrc/config.h"
#include "hrc/eval.h"

namespace hrc {

struct TrainOptions {
  Config config;
  int envs = 8;
  int threads = 0;  // 0: all cores
  uint64_t seed = 0;
  long steps = 0;  // total environment steps; 0: config learner.total_steps (also on resume)
  std::string out_dir = "runs/latest";
  bool resume = false;   // continue the run in out_dir from its checkpoint
  bool evaluate = true;  // evaluate against the baselines at the end
  bool progress = true;  // live progress line on stderr
};

struct TrainResult {
  std::string run_dir;
  long timesteps = 0;
  double wall_s = 0, collect_s = 0, update_s = 0;
  std::vector<EvalResult> evaluation;  // trained policy first, then the baselines
};

// Runs (or resumes) a training run. Throws ConfigError, ModelError or CheckpointError.
TrainResult Train(const TrainOptions& options);

}  // namespace hrc

#endif  // HRC_TRAIN_H_
