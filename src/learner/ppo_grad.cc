#include "ppo_grad.h"

#include <algorithm>
#include <cmath>

#include "hrc/base/clock.h"
#include "hrc/learner/ppo.h"

namespace hrc::learner {

MinibatchStats PpoGradient::Compute(const float* params, const float* rows, const uint8_t* masks,
                                    const int64_t* idx, int n, const PpoCoefficients& coef,
                                    float* grad, const double* advantage_moments) {
  const int D = s_.input_dim, A = s_.num_actions, W = D + kRowExtra;
  // gather the minibatch
  x_.resize(n, D);
  mask_.resize(size_t(n) * A);
  for (Eigen::VectorXd& column : columns_) column.resize(n);
  for (int r = 0; r < n; ++r) {
    const float* row = rows + idx[r] * W;
    std::copy(row, row + D, x_.row(r).data());
    for (int k = 0; k < kRowExtra; ++k) columns_[k](r) = row[D + k];
    std::copy(masks + idx[r] * A, masks + idx[r] * A + A, mask_.begin() + size_t(r) * A);
  }
  // both heads forward
  actor_.Forward(s_, s_.actor, params, x_);
  critic_.Forward(s_, s_.critic, params, x_);
  const RowMatrix& logits = actor_.Output();
  const RowMatrix& value = critic_.Output();

  // advantages, normalized over the minibatch (unbiased std, as torch's std())
  Eigen::VectorXd adv = columns_[kColAdvantage];
  if (coef.normalize_advantage && advantage_moments) {
    adv = (adv.array() - advantage_moments[0]) / (advantage_moments[1] + 1e-8);
  } else if (coef.normalize_advantage && n > 1) {
    const double mean = adv.mean();
    const double std = std::sqrt((adv.array() - mean).square().sum() / (n - 1));
    adv = (adv.array() - mean) / (std + 1e-8);
  }

  // per row: masked log-softmax, clipped surrogate, entropy, value loss and their gradients
  MinibatchStats out;
  dlogits_.setZero(n, A);
  dvalue_.resize(n, 1);
  const double eps = coef.clip_range, inv_n = 1.0 / n;
  std::vector<double> logp(A), p(A);
  for (int r = 0; r < n; ++r) {
    const uint8_t* mask = mask_.data() + size_t(r) * A;
    double max_z = -INFINITY;
    for (int j = 0; j < A; ++j) {
      if (mask[j]) max_z = std::max(max_z, double(logits(r, j)));
    }
    double sum = 0;
    for (int j = 0; j < A; ++j) sum += mask[j] ? std::exp(double(logits(r, j)) - max_z) : 0;
    const double lse = max_z + std::log(sum);
    double entropy = 0;
    for (int j = 0; j < A; ++j) {
      logp[j] = mask[j] ? double(logits(r, j)) - lse : 0;
      p[j] = mask[j] ? std::exp(logp[j]) : 0;
      entropy -= p[j] * logp[j];
    }
    const int a = static_cast<int>(columns_[kColAction](r));
    double g;  // d policy loss / d log pi(a)
    if (coef.imitation) {
      out.policy -= logp[a] * inv_n;
      int best = a;
      for (int j = 0; j < A; ++j) {
        if (mask[j] && logp[j] > logp[best]) best = j;
      }
      out.agreement += (best == a) * inv_n;
      out.entropy -= entropy * inv_n;
      g = -inv_n;
    } else {
      const double log_ratio = logp[a] - columns_[kColLogProb](r);
      const double ratio = std::exp(log_ratio);
      const double clipped = std::clamp(ratio, 1 - eps, 1 + eps);
      const double s1 = adv(r) * ratio, s2 = adv(r) * clipped;
      const bool in_range = ratio >= 1 - eps && ratio <= 1 + eps;
      // torch.min sends the gradient to the smaller term (half to each on a tie); the clamped
      // term passes it only inside the clip range
      const double through = s1 < s2 ? 1.0 : s1 > s2 ? double(in_range) : 0.5 + 0.5 * in_range;
      out.policy -= std::min(s1, s2) * inv_n;
      out.entropy -= entropy * inv_n;
      out.clip_fraction += (std::abs(ratio - 1) > eps) * inv_n;
      out.approx_kl += ((ratio - 1) - log_ratio) * inv_n;
      g = -adv(r) * ratio * through * inv_n;
    }
    for (int j = 0; j < A; ++j) {
      if (!mask[j]) continue;
      const double d_entropy = coef.ent_coef * inv_n * p[j] * (logp[j] + entropy);
      dlogits_(r, j) = static_cast<float>(g * ((j == a) - p[j]) + d_entropy);
    }
    // value loss, with optional clipping around the rollout's value
    const double v = value(r, 0), old_v = columns_[kColValue](r), ret = columns_[kColReturn](r);
    double vc = v, pass = 1;
    if (coef.clip_range_vf > 0) {
      vc = old_v + std::clamp(v - old_v, -coef.clip_range_vf, coef.clip_range_vf);
      pass = std::abs(v - old_v) <= coef.clip_range_vf;
    }
    out.value += (ret - vc) * (ret - vc) * inv_n;
    dvalue_(r, 0) = static_cast<float>(coef.vf_coef * 2 * inv_n * (vc - ret) * pass);
  }

  // both heads backward
  std::fill(grad, grad + s_.size(), 0.f);
  actor_.Backward(s_, s_.actor, params, dlogits_, grad, x_);
  critic_.Backward(s_, s_.critic, params, dvalue_, grad, x_);
  return out;
}

double ClipGradNorm(float* grad, int64_t n, double max_norm) {
  double sq = 0;
  for (int64_t i = 0; i < n; ++i) sq += double(grad[i]) * grad[i];
  const double norm = std::sqrt(sq);
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1) {
    const float c = static_cast<float>(coef);
    for (int64_t i = 0; i < n; ++i) grad[i] *= c;
  }
  return norm;
}

void AdamStep(float* params, const float* grad, float* m, float* v, int64_t n, int64_t step,
              double lr, double eps) {
  constexpr float kBeta1 = 0.9f, kBeta2 = 0.999f;
  const double bias1 = 1 - std::pow(0.9, double(step));
  const double bias2 = 1 - std::pow(0.999, double(step));
  const float step_size = static_cast<float>(lr / bias1);
  const float root_bias2 = static_cast<float>(std::sqrt(bias2)), e = static_cast<float>(eps);
  for (int64_t i = 0; i < n; ++i) {
    m[i] = m[i] * kBeta1 + grad[i] * (1 - kBeta1);
    v[i] = v[i] * kBeta2 + (1 - kBeta2) * grad[i] * grad[i];
    params[i] -= step_size * m[i] / (std::sqrt(v[i]) / root_bias2 + e);
  }
}

}  // namespace hrc::learner

namespace hrc {

UpdateFloor MeasureUpdateFloor(const LearnerConfig& config, int obs_dim, int num_actions,
                               double seconds) {
  UpdateFloor out;
  out.flops_per_sample =
      3 * 2 * learner::SpecFor(obs_dim, num_actions, learner::ShapeOf(config)).macs();
  // the first layer's product on a minibatch, as the update runs it
  const int n = config.batch_size, h = config.hidden;
  learner::RowMatrix x = learner::RowMatrix::Random(n, obs_dim);
  learner::RowMatrix w = learner::RowMatrix::Random(h, obs_dim), y(n, h);
  long reps = 0;
  const double t0 = MonotonicSeconds();
  double t = t0;
  while (t - t0 < seconds) {
    for (int i = 0; i < 100; ++i) {
      y.noalias() = x * w.transpose();
      x(0, 0) += 1e-9f * y(0, 0);  // keeps the products from being optimized away
    }
    reps += 100;
    t = MonotonicSeconds();
  }
  out.gemm_gflops = 2.0 * n * obs_dim * h * reps / (t - t0) / 1e9;
  return out;
}

}  // namespace hrc
