// The actor-critic's forward pass for one observation at a time, in Eigen and torch-free: what
// rollout collection runs inside the environments' worker threads while torch stays on the
// learner thread. Internal to the learner.
#ifndef HRC_SRC_LEARNER_ROW_NET_H_
#define HRC_SRC_LEARNER_ROW_NET_H_

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace hrc::learner {

// One dense layer, y = W x + b.
struct RowLayer {
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weight;
  Eigen::VectorXf bias;
};

// Actor and critic MLPs (2 tanh hidden layers each), as learner::ActorCritic, for one row.
// Thread-safety contract: set only from the learner thread while no worker uses it; Forward
// may then run concurrently from any number of threads (it only reads the weights).
class RowNet {
 public:
  // pi1, pi2, pi_out, vf1, vf2, vf_out
  RowLayer layers[6];

  // Writes the logits (num_actions floats) and the value of the observation `obs`.
  void Forward(const float* obs, float* logits, float* value) const {
    Eigen::Map<const Eigen::VectorXf> x(obs, layers[0].weight.cols());
    Eigen::Map<Eigen::VectorXf> z(logits, layers[2].weight.rows());
    Eigen::VectorXf h = (layers[0].weight * x + layers[0].bias).array().tanh();
    h = (layers[1].weight * h + layers[1].bias).array().tanh().eval();
    z = layers[2].weight * h + layers[2].bias;
    *value = Value(obs);
  }

  // Returns the value of the observation `obs`.
  float Value(const float* obs) const {
    Eigen::Map<const Eigen::VectorXf> x(obs, layers[3].weight.cols());
    Eigen::VectorXf h = (layers[3].weight * x + layers[3].bias).array().tanh();
    h = (layers[4].weight * h + layers[4].bias).array().tanh().eval();
    return (layers[5].weight * h + layers[5].bias)(0);
  }
};

// A categorical distribution over the valid actions of one row, in double precision: what
// learner::MaskedCategorical computes for a batch (invalid actions have probability 0).
struct RowDistribution {
  std::vector<double> probs;  // num_actions entries, summing to 1 over the valid ones
  double log_normalizer = 0;  // log sum over valid actions of exp(logit - max)
  double max_logit = 0;

  RowDistribution(const float* logits, const uint8_t* mask, int n) : probs(n, 0.0) {
    max_logit = -INFINITY;
    for (int a = 0; a < n; ++a) {
      if (mask[a]) max_logit = std::max(max_logit, double(logits[a]));
    }
    double total = 0;
    for (int a = 0; a < n; ++a) {
      if (mask[a]) total += probs[a] = std::exp(double(logits[a]) - max_logit);
    }
    for (double& p : probs) p /= total;
    log_normalizer = std::log(total);
  }

  // Returns log pi(a) of a valid action `a`.
  double LogProb(const float* logits, int a) const {
    return double(logits[a]) - max_logit - log_normalizer;
  }
};

}  // namespace hrc::learner

#endif  // HRC_SRC_LEARNER_ROW_NET_H_
