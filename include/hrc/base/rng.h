// A small, portable, seedable random generator (same stream on every platform and compiler).
#ifndef HRC_BASE_RNG_H_
#define HRC_BASE_RNG_H_

#include <array>
#include <cstdint>

#include "hrc/base/range.h"

namespace hrc {

// SplitMix64-seeded xoshiro256** generator.
class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { Seed(seed); }

  // Restarts the stream from `seed`.
  void Seed(uint64_t seed);

  // Returns and restores the generator state (for checkpoints).
  std::array<uint64_t, 4> state() const { return {s_[0], s_[1], s_[2], s_[3]}; }
  void set_state(const std::array<uint64_t, 4>& s) {
    for (int i = 0; i < 4; ++i) s_[i] = s[i];
  }

  // Returns 64 random bits.
  uint64_t Next();

  // Returns a uniform double in [0, 1).
  double Uniform() { return (Next() >> 11) * 0x1.0p-53; }

  // Returns a uniform double in [range.min, range.max].
  double Uniform(const Range& range) { return range.min + (range.max - range.min) * Uniform(); }

  // Returns a standard normal draw (Box-Muller; two uniforms per call).
  double Normal();

  // Returns an exponential draw with mean `mean` (0 for mean 0).
  double Exponential(double mean);

  // Returns an index drawn with probability proportional to `weights[i]` (n > 0, sum > 0).
  int Categorical(const double* weights, int n);

 private:
  uint64_t s_[4];
};

}  // namespace hrc

#endif  // HRC_BASE_RNG_H_
