#include "network.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "hrc/env/observation.h"

namespace hrc::learner {
namespace {

using ConstMatrixMap = Eigen::Map<const RowMatrix>;
using MatrixMap = Eigen::Map<RowMatrix>;

ConstMatrixMap Weight(const float* params, const DenseLayer& l) {
  return ConstMatrixMap(params + l.offset, l.out, l.in);
}
Eigen::Map<const Eigen::RowVectorXf> Bias(const float* params, const DenseLayer& l) {
  return Eigen::Map<const Eigen::RowVectorXf>(params + l.offset + int64_t(l.out) * l.in, l.out);
}

// the layers of one head from its input width, hidden widths and output width
Head MakeHead(const std::string& prefix, int in, const std::vector<int>& hidden, int out,
              double out_gain, std::vector<int> columns) {
  Head h;
  h.prefix = prefix;
  h.columns = std::move(columns);
  for (int width : hidden) {
    if (width < 1) throw std::invalid_argument("network: a hidden layer of width 0");
    h.layers.push_back({in, width, true, std::sqrt(2.0), 0});
    in = width;
  }
  h.layers.push_back({in, out, false, out_gain, 0});
  return h;
}

// applies the activation to `y` in place
void Activate(Activation a, RowMatrix* y) {
  if (a == Activation::kTanh) {
    *y = y->array().tanh();
  } else {
    *y = y->array().max(0.f);
  }
}

// multiplies `d` by the activation's derivative at its output `y`
void ActivationBackward(Activation a, const RowMatrix& y, RowMatrix* d) {
  if (a == Activation::kTanh) {
    *d = d->array() * (1 - y.array().square());  // tanh' = 1 - tanh^2
  } else {
    *d = d->array() * (y.array() > 0.f).cast<float>();
  }
}

}  // namespace

int64_t NetworkSpec::size() const {
  const DenseLayer& last = critic.layers.back();
  return last.offset + int64_t(last.out) * last.in + last.out;
}

double NetworkSpec::macs() const {
  double macs = 0;
  for (const Head* h : {&actor, &critic}) {
    for (const DenseLayer& l : h->layers) macs += double(l.in) * l.out;
  }
  return macs;
}

bool NetworkSpec::critic_reads_more() const {
  if (actor.columns.empty()) return false;
  if (critic.columns.empty()) return true;
  for (int c : critic.columns) {
    if (std::find(actor.columns.begin(), actor.columns.end(), c) == actor.columns.end()) {
      return true;
    }
  }
  return false;
}

std::string NetworkSpec::Describe() const {
  std::ostringstream s;
  for (const Head* h : {&actor, &critic}) {
    s << (h == &actor ? "actor " : ", critic ") << h->in_dim(input_dim);
    if (!h->columns.empty()) s << " of " << input_dim << " columns";
    for (const DenseLayer& l : h->layers) s << ">" << l.out;
  }
  s << " " << ActivationName(activation);
  return s.str();
}

int InputDim(int obs_dim, const NetworkShape& shape) {
  return obs_dim +
         (shape.critic_input == CriticInput::kOracle ? ObsDim(PerceptionMode::kOracle) : 0);
}

NetworkSpec SpecFor(int obs_dim, int num_actions, const NetworkShape& shape) {
  NetworkOptions o;
  o.input_dim = InputDim(obs_dim, shape);
  o.num_actions = num_actions;
  o.actor_hidden = o.critic_hidden = std::vector<int>(shape.depth, shape.hidden);
  o.activation = shape.activation;
  if (o.input_dim > obs_dim) {
    // asymmetric: the actor reads the observation only, the critic the whole row
    for (int c = 0; c < obs_dim; ++c) o.actor_columns.push_back(c);
  }
  return MakeNetworkSpec(o);
}

NetworkSpec MakeNetworkSpec(const NetworkOptions& o) {
  if (o.input_dim < 1 || o.num_actions < 1) {
    throw std::invalid_argument("network: no inputs or no actions");
  }
  for (const std::vector<int>* columns : {&o.actor_columns, &o.critic_columns}) {
    for (int c : *columns) {
      if (c < 0 || c >= o.input_dim) {
        throw std::invalid_argument("network: input column " + std::to_string(c) +
                                    " outside the row of " + std::to_string(o.input_dim));
      }
    }
  }
  NetworkSpec s;
  s.input_dim = o.input_dim;
  s.num_actions = o.num_actions;
  s.activation = o.activation;
  auto in = [&](const std::vector<int>& columns) {
    return columns.empty() ? o.input_dim : int(columns.size());
  };
  s.actor =
      MakeHead("pi", in(o.actor_columns), o.actor_hidden, o.num_actions, 0.01, o.actor_columns);
  s.critic = MakeHead("vf", in(o.critic_columns), o.critic_hidden, 1, 1.0, o.critic_columns);
  int64_t at = 0;
  for (Head* h : {&s.actor, &s.critic}) {
    for (DenseLayer& l : h->layers) {
      l.offset = at;
      at += int64_t(l.out) * l.in + l.out;
    }
  }
  return s;
}

void ForwardRow(const NetworkSpec& spec, const Head& h, const float* params, const float* input,
                float* out) {
  Eigen::VectorXf x;
  if (h.columns.empty()) {
    x = Eigen::Map<const Eigen::VectorXf>(input, spec.input_dim);
  } else {
    x.resize(Eigen::Index(h.columns.size()));
    for (size_t k = 0; k < h.columns.size(); ++k) x(Eigen::Index(k)) = input[h.columns[k]];
  }
  for (const DenseLayer& l : h.layers) {
    Eigen::VectorXf y = Weight(params, l) * x + Bias(params, l).transpose();
    if (l.activated && spec.activation == Activation::kTanh) y = y.array().tanh();
    if (l.activated && spec.activation == Activation::kRelu) y = y.array().max(0.f);
    x = std::move(y);
  }
  std::copy(x.data(), x.data() + x.size(), out);
}

RowDistribution::RowDistribution(const float* logits, const uint8_t* mask, int n) : probs(n, 0.0) {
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

int RowDistribution::Mode() const {
  return static_cast<int>(std::max_element(probs.begin(), probs.end()) - probs.begin());
}

void HeadPass::Forward(const NetworkSpec& spec, const Head& h, const float* params,
                       const RowMatrix& rows) {
  const RowMatrix* x = &rows;
  if (!h.columns.empty()) {
    x_.resize(rows.rows(), Eigen::Index(h.columns.size()));
    for (size_t k = 0; k < h.columns.size(); ++k) x_.col(Eigen::Index(k)) = rows.col(h.columns[k]);
    x = &x_;
  }
  act_.resize(h.layers.size());
  for (size_t j = 0; j < h.layers.size(); ++j) {
    const DenseLayer& l = h.layers[j];
    RowMatrix& y = act_[j];
    y.noalias() = (j == 0 ? *x : act_[j - 1]) * Weight(params, l).transpose();
    y.rowwise() += Bias(params, l);
    if (l.activated) Activate(spec.activation, &y);
  }
}

void HeadPass::Backward(const NetworkSpec& spec, const Head& h, const float* params,
                        const RowMatrix& dy, float* grad, const RowMatrix& rows) {
  const RowMatrix& x = h.columns.empty() ? rows : x_;
  const RowMatrix* d = &dy;
  for (size_t j = h.layers.size(); j-- > 0;) {
    const DenseLayer& l = h.layers[j];
    const RowMatrix& below = j == 0 ? x : act_[j - 1];
    MatrixMap(grad + l.offset, l.out, l.in).noalias() += d->transpose() * below;
    Eigen::Map<Eigen::RowVectorXf>(grad + l.offset + int64_t(l.out) * l.in, l.out) +=
        d->colwise().sum();
    if (j == 0) break;
    // through the layer below's activation
    d_prev_.noalias() = *d * Weight(params, l);
    ActivationBackward(spec.activation, act_[j - 1], &d_prev_);
    std::swap(d_, d_prev_);
    d = &d_;
  }
}

}  // namespace hrc::learner
