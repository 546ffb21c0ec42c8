#include "hrc/base/rng.h"

#include <gtest/gtest.h>

namespace hrc {
namespace {

TEST(RngTest, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    uint64_t x = a.Next();
    EXPECT_EQ(x, b.Next());
    differs |= x != c.Next();
  }
  EXPECT_TRUE(differs);
}

TEST(RngTest, UniformStaysInRange) {
  Rng r(1);
  double lo = 1, hi = 0;
  for (int i = 0; i < 10000; ++i) {
    double u = r.Uniform(Range{2, 3});
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    ASSERT_GE(u, 2);
    ASSERT_LE(u, 3);
  }
  EXPECT_LT(lo, 2.01);
  EXPECT_GT(hi, 2.99);
}

TEST(RngTest, CategoricalFollowsWeightsAndSkipsZeros) {
  Rng r(3);
  double w[3] = {1, 0, 3};
  int count[3] = {};
  for (int i = 0; i < 20000; ++i) ++count[r.Categorical(w, 3)];
  EXPECT_EQ(count[1], 0);
  EXPECT_NEAR(count[2] / 20000.0, 0.75, 0.02);
}

}  // namespace
}  // namespace hrc
