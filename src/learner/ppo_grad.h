// The Masked-PPO minibatch step in Eigen (torch-free): losses, their gradient with respect to all
// actor-critic parameters, global-norm clipping and Adam, on one flat parameter vector. The math
// is that of ppo_math.h (sb3-contrib MaskablePPO), which the tests hold it to; it exists because
// Debian's libtorch links a generic BLAS (a 64x64 matrix product takes ~130 us there, ~18 us in
// Eigen), which made the update phase most of a training run. Internal to the learner.
#ifndef HRC_SRC_LEARNER_PPO_GRAD_H_
#define HRC_SRC_LEARNER_PPO_GRAD_H_

#include <cstdint>
#include <vector>

#include "network.h"

namespace hrc::learner {

// The columns of one rollout row (after the network's input_dim input floats).
enum RowColumn { kColAction = 0, kColLogProb, kColValue, kColAdvantage, kColReturn, kRowExtra };

// The PPO coefficients of a minibatch step.
struct PpoCoefficients {
  double clip_range = 0.2, clip_range_vf = 0, ent_coef = 0, vf_coef = 0.5;
  bool normalize_advantage = true;
  // imitation (behaviour cloning): the policy loss is the cross-entropy -mean log pi(a) of the
  // rows' actions (a teacher's) instead of the clipped surrogate; value and entropy terms stay
  bool imitation = false;
};

// What one minibatch measured: the losses (entropy as the loss term, -mean entropy) and the
// clipping and KL statistics, as ComputePpoLosses reports them; in imitation, the share of rows
// whose most likely valid action is the row's action.
struct MinibatchStats {
  double policy = 0, value = 0, entropy = 0, clip_fraction = 0, approx_kl = 0, agreement = 0;
};

// Computes one minibatch's losses and writes their gradient into `grad` (spec.size() floats).
// The minibatch is rows[idx[0..n)] of a rollout whose rows hold input_dim + kRowExtra floats
// and whose masks hold num_actions bytes per row. Keeps its work matrices between calls (no
// allocation once they have grown). With `advantage_moments` ({mean, std}), advantages are
// normalized with them instead of the minibatch's own (a data-parallel minibatch: the moments
// of all ranks' rows). Not thread-safe: one instance per thread.
class PpoGradient {
 public:
  explicit PpoGradient(const NetworkSpec& spec) : s_(spec) {}

  MinibatchStats Compute(const float* params, const float* rows, const uint8_t* masks,
                         const int64_t* idx, int n, const PpoCoefficients& coef, float* grad,
                         const double* advantage_moments = nullptr);

 private:
  NetworkSpec s_;
  RowMatrix x_, dlogits_, dvalue_;
  HeadPass actor_, critic_;
  Eigen::VectorXd columns_[kRowExtra];  // the minibatch's action, log prob, value, ...
  std::vector<uint8_t> mask_;
};

// Scales `grad` so that its Euclidean norm is at most max_norm (as clip_grad_norm_ does over all
// parameters: factor max_norm / (norm + 1e-6) when below 1). Returns the norm before clipping.
double ClipGradNorm(float* grad, int64_t n, double max_norm);

// torch::optim::Adam's step (betas 0.9 / 0.999, no weight decay) on flat vectors; `step` counts
// the steps taken, this one included.
void AdamStep(float* params, const float* grad, float* m, float* v, int64_t n, int64_t step,
              double lr, double eps);

}  // namespace hrc::learner

#endif  // HRC_SRC_LEARNER_PPO_GRAD_H_
