// The actor-critic network, described once: which columns of the input row each head reads and
// its dense layers, in the order of one flat parameter vector. The forward pass of one row (what
// collection, evaluation and serving act with) and of a minibatch with its backward pass (what
// the update runs) both read this description; the torch module of ppo_math.h is built from it
// too, as the checkpoint format and the autograd oracle of the tests. Torch-free (Eigen).
// Internal to the learner.
//
// A recurrent actor (GRU) would be a third kind of layer here: its parameters in the same flat
// vector, its hidden state a per-environment input column block that collection writes back
// (docs/DESIGN.md, "The network").
#ifndef HRC_SRC_LEARNER_NETWORK_H_
#define HRC_SRC_LEARNER_NETWORK_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell.h"

namespace hrc::learner {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One dense layer y = W x + b, followed by the network's activation unless it is a head's last
// layer. Its weight [out, in] (row-major) starts at `offset` in the flat parameters; its bias
// [out] follows the weight.
struct DenseLayer {
  int in = 0, out = 0;
  bool activated = true;
  double init_gain = 1;  // orthogonal initialization gain (sb3: sqrt(2) hidden, 0.01 / 1 heads)
  int64_t offset = 0;
};

// One head of the network: the columns of the input row it reads and its layers.
struct Head {
  std::string prefix;        // the torch modules' names: prefix1, prefix2, ..., prefix_out
  std::vector<int> columns;  // input columns in the order the first layer sees them; empty: all
  std::vector<DenseLayer> layers;

  int in_dim(int input_dim) const { return columns.empty() ? input_dim : int(columns.size()); }
  int out_dim() const { return layers.back().out; }
};

// The whole actor-critic: the actor's logits and the critic's value from one input row.
struct NetworkSpec {
  int input_dim = 0;  // floats per input row
  int num_actions = 0;
  Activation activation = Activation::kTanh;
  Head actor, critic;  // in parameter order: the actor's layers, then the critic's

  // Returns the number of floats of all parameters.
  int64_t size() const;
  // Returns the multiply-adds of one row's forward pass through both heads.
  double macs() const;
  // Returns whether the critic reads columns the actor does not (an asymmetric actor-critic:
  // a deployed actor then has no value).
  bool critic_reads_more() const;
  // Returns a one-line description ("actor IN>64>64>ACTIONS tanh, critic IN>64>64>1").
  std::string Describe() const;
};

// What a network is made of: the input width, the hidden layers of each head, the activation,
// and which input columns each head reads (empty: all of them).
struct NetworkOptions {
  int input_dim = 0, num_actions = 0;
  std::vector<int> actor_hidden = {64, 64}, critic_hidden = {64, 64};
  Activation activation = Activation::kTanh;
  std::vector<int> actor_columns, critic_columns;
};

// Returns the description of the network `o` asks for, its layers laid out actor first. Throws
// std::invalid_argument for a head without layers' inputs (a column outside the row, a zero
// width).
NetworkSpec MakeNetworkSpec(const NetworkOptions& o);

// Writes head `h`'s outputs for one input row `input` (spec.input_dim floats) into `out`
// (h.out_dim() floats). Thread-safe: reads only `params` and `spec`.
void ForwardRow(const NetworkSpec& spec, const Head& h, const float* params, const float* input,
                float* out);

// A categorical distribution over the valid actions of one row, in double precision: what
// learner::MaskedCategorical computes for a batch (invalid actions have probability 0).
struct RowDistribution {
  std::vector<double> probs;  // num_actions entries, summing to 1 over the valid ones
  double log_normalizer = 0;  // log sum over valid actions of exp(logit - max)
  double max_logit = 0;

  RowDistribution(const float* logits, const uint8_t* mask, int n);

  // Returns log pi(a) of a valid action `a`.
  double LogProb(const float* logits, int a) const {
    return double(logits[a]) - max_logit - log_normalizer;
  }
  // Returns the most likely valid action (the first of equals).
  int Mode() const;
};

// The minibatch forward and backward pass of one head, keeping its work matrices between calls
// (no allocation once they have grown). Not thread-safe: one instance per thread.
class HeadPass {
 public:
  // Runs the head on `rows` (n rows of input_dim floats, the minibatch gathered); Output() then
  // holds its n x out_dim outputs.
  void Forward(const NetworkSpec& spec, const Head& h, const float* params, const RowMatrix& rows);
  const RowMatrix& Output() const { return act_.back(); }
  // Adds the gradient of the loss whose derivative with respect to Output() is `dy` into `grad`
  // (the flat parameters' layout). Call after Forward, with the same spec, head, parameters and
  // rows.
  void Backward(const NetworkSpec& spec, const Head& h, const float* params, const RowMatrix& dy,
                float* grad, const RowMatrix& rows);

 private:
  RowMatrix x_;                 // the head's input columns (a copy only if it selects columns)
  std::vector<RowMatrix> act_;  // each layer's output, after its activation
  RowMatrix d_, d_prev_;
};

// The network a trainer or a checkpoint describes: `depth` hidden layers of `hidden` units per
// head (learner.hidden, learner.depth, learner.activation). The actor reads the observation; the
// critic reads it too, or, with CriticInput::kOracle, the input row holds the observation
// followed by the oracle layout's fields and the critic reads the whole row
// (learner.critic_input).
struct NetworkShape {
  int hidden = 64, depth = 2;
  Activation activation = Activation::kTanh;
  CriticInput critic_input = CriticInput::kObservation;
};

// Returns the shape learner.* keys ask for.
inline NetworkShape ShapeOf(const LearnerConfig& c) {
  return {c.hidden, c.depth, c.activation, c.critic_input};
}

// Returns the floats of the input row of a network of `shape` on observations of obs_dim floats:
// obs_dim, plus the oracle layout's fields for CriticInput::kOracle.
int InputDim(int obs_dim, const NetworkShape& shape);

// Returns the description of a network of `shape` on observations of obs_dim floats (its input
// rows are InputDim(obs_dim, shape) wide; the actor reads their first obs_dim columns).
NetworkSpec SpecFor(int obs_dim, int num_actions, const NetworkShape& shape);

// A trained network: its description and its flat parameters (the spec's layout).
struct TrainedNetwork {
  NetworkSpec spec;
  std::vector<float> params;
};

// Reads the network of the checkpoint file `file` for observations of `mode` (with the goal
// filter's `leave` model), checking its checksum, shapes, observation layout and finite
// parameters. Throws CheckpointError naming the file. Defined with the checkpoint format
// (checkpoint.cc).
TrainedNetwork ReadTrainedNetwork(const std::string& file, PerceptionMode mode, LeaveModel leave,
                                  const Cell& cell);

}  // namespace hrc::learner

#endif  // HRC_SRC_LEARNER_NETWORK_H_
