#include "hrc/perception/sensors.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hrc {

void CheckSensorTiming(const SensorTiming& t, const char* what) {
  if (!(t.rate_hz > 0 && t.rate_hz <= 1000)) {
    throw std::invalid_argument(std::string(what) + ": rate_hz " + std::to_string(t.rate_hz) +
                                " outside (0, 1000]");
  }
  if (!(t.latency_s >= 0 && t.latency_s <= 10)) {
    throw std::invalid_argument(std::string(what) + ": latency_s " + std::to_string(t.latency_s) +
                                " outside [0, 10]");
  }
  if (t.rate_hz * t.latency_s >= kMaxSensorInFlight) {
    throw std::invalid_argument(std::string(what) + ": rate_hz * latency_s must stay below " +
                                std::to_string(kMaxSensorInFlight) + " readings in flight");
  }
}

namespace {

void CheckProbability(double p, const std::string& what) {
  if (!(p >= 0 && p <= 1)) {
    throw std::invalid_argument(what + " " + std::to_string(p) + " outside [0, 1]");
  }
}

// the sample times t0 + k / rate_hz of a sampled sensor up to `t`: calls take() with each
template <typename F>
void TakeDue(double t, double rate_hz, double t0, long* next_sample, F&& take) {
  for (double at = t0 + *next_sample / rate_hz; at <= t + 1e-9; at = t0 + *next_sample / rate_hz) {
    take(at);
    ++*next_sample;
  }
}

}  // namespace

ZoneScanners::ZoneScanners(const ZoneScannerConfig& config, const CellLayout& layout)
    : config_(config), zones_(layout.zone) {
  CheckSensorTiming(config.timing, "zone scanners");
  CheckProbability(config.miss_rate, "zone scanners: miss_rate");
  if (!(config.radius_m > 0)) throw std::invalid_argument("zone scanners: radius_m must be > 0");
  if (zones_.empty() || zones_.size() > 32) {
    throw std::invalid_argument("zone scanners: 1 to 32 zones, got " +
                                std::to_string(zones_.size()));
  }
}

void ZoneScanners::Reset(uint64_t seed, double t, ZoneScannerState* s) const {
  *s = ZoneScannerState();
  s->rng.Seed(seed ^ 0x5ca77e25ULL);
  s->t0 = t;
}

bool ZoneScanners::Step(double t, const Point2& position, ZoneScannerState* s) const {
  TakeDue(t, config_.timing.rate_hz, s->t0, &s->next_sample, [&](double taken) {
    uint32_t bits = 0;
    for (size_t z = 0; z < zones_.size(); ++z) {
      const double d = std::hypot(position[0] - zones_[z][0], position[1] - zones_[z][1]);
      if (d > config_.radius_m) continue;
      ++s->readings;
      // an occupied zone is missed with the miss rate (a draw only then)
      if (s->rng.Uniform() < config_.miss_rate) {
        ++s->misses;
        continue;
      }
      bits |= 1u << z;
    }
    s->in_flight.Push(taken + config_.timing.latency_s, bits);
  });
  return s->in_flight.Deliver(t, &s->occupied) > 0;
}

std::vector<std::vector<double>> ActivityConfig::Uniform(int n, double accuracy) {
  std::vector<std::vector<double>> m(n, std::vector<double>(n, 0));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) m[i][j] = i == j ? accuracy : (1 - accuracy) / std::max(1, n - 1);
  }
  if (n == 1) m[0][0] = 1;
  return m;
}

ActivityRecognizer::ActivityRecognizer(const ActivityConfig& config, int num_tasks)
    : config_(config), num_tasks_(num_tasks) {
  CheckSensorTiming(config.timing, "activity recognition");
  if (num_tasks < 1 || num_tasks > kMaxTasks) {
    throw std::invalid_argument("activity recognition: 1 to " + std::to_string(kMaxTasks) +
                                " tasks, got " + std::to_string(num_tasks));
  }
  if (static_cast<int>(config.confusion.size()) != num_tasks) {
    throw std::invalid_argument("activity recognition: the confusion matrix has " +
                                std::to_string(config.confusion.size()) + " rows, the cell " +
                                std::to_string(num_tasks) + " tasks");
  }
  for (int i = 0; i < num_tasks; ++i) {
    const std::vector<double>& row = config.confusion[i];
    if (static_cast<int>(row.size()) != num_tasks) {
      throw std::invalid_argument("activity recognition: confusion row " + std::to_string(i) +
                                  " has " + std::to_string(row.size()) + " entries, expected " +
                                  std::to_string(num_tasks));
    }
    double sum = 0;
    for (double p : row) {
      CheckProbability(p, "activity recognition: a confusion entry");
      sum += p;
    }
    if (std::fabs(sum - 1) > 1e-6) {
      throw std::invalid_argument("activity recognition: confusion row " + std::to_string(i) +
                                  " sums to " + std::to_string(sum) + ", not 1");
    }
  }
}

void ActivityRecognizer::Reset(uint64_t seed, double t, ActivityState* s) const {
  *s = ActivityState();
  s->rng.Seed(seed ^ 0xac7171e5ULL);
  s->t0 = t;
}

bool ActivityRecognizer::Step(double t, int task, ActivityState* s) const {
  TakeDue(t, config_.timing.rate_hz, s->t0, &s->next_sample, [&](double taken) {
    const int label = s->rng.Categorical(config_.confusion[task].data(), num_tasks_);
    s->in_flight.Push(taken + config_.timing.latency_s, label);
  });
  return s->in_flight.Deliver(t, &s->reported) > 0;
}

OperatorSignal::OperatorSignal(const OperatorSignalConfig& config) : config_(config) {
  CheckSensorTiming({1, config.latency_s}, "operator signal");
  CheckProbability(config.send_probability, "operator signal: send_probability");
}

void OperatorSignal::Reset(uint64_t seed, double t, const HumanState& h,
                           OperatorSignalState* s) const {
  (void)t;
  *s = OperatorSignalState();
  s->rng.Seed(seed ^ 0xd0e5d0e5ULL);
  s->tasks_seen = h.tasks_started;
  s->task = h.task;
}

int OperatorSignal::Step(double t, const HumanState& h, OperatorSignalState* s) const {
  if (h.tasks_started != s->tasks_seen) {
    // the task the human was at ended (at most one per control tick)
    ++s->ended;
    if (s->rng.Uniform() < config_.send_probability) {
      ++s->sent;
      s->in_flight.Push(t + config_.latency_s, s->task);
    }
    s->tasks_seen = h.tasks_started;
  }
  s->task = h.task;
  const int n = s->in_flight.Deliver(t, &s->last_done);
  if (n > 0) s->last_done_t = t;
  return n;
}

ProcessSignals::ProcessSignals(const ProcessSignalConfig& config) : config_(config) {
  CheckSensorTiming(config.timing, "process signals");
}

void ProcessSignals::Reset(double t, const ProcessState& line, ProcessSignalState* s) const {
  *s = ProcessSignalState();
  s->reported = line;  // the reading at t: known
  s->t0 = t;
  s->next_sample = 1;
}

bool ProcessSignals::Step(double t, const ProcessState& line, ProcessSignalState* s) const {
  TakeDue(t, config_.timing.rate_hz, s->t0, &s->next_sample,
          [&](double taken) { s->in_flight.Push(taken + config_.timing.latency_s, line); });
  return s->in_flight.Deliver(t, &s->reported) > 0;
}

}  // namespace hrc
