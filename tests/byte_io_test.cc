// The field-by-field encoding of states (byte_io.h): hand-computed bytes, round trips of every
// kind of field, and malformed bytes refused.
#include "hrc/base/byte_io.h"

#include <gtest/gtest.h>

#include "hrc/base/rng.h"

namespace hrc {
namespace {

enum class Colour : int { kRed = 1, kBlue = 7 };

struct Inner {
  bool flag = false;
  double x = 0;
};

template <typename V>
void Fields(V& v, Inner& s) {
  v(s.flag, s.x);
}

struct Outer {
  int count = 0;
  uint64_t key = 0;
  Colour colour = Colour::kRed;
  std::array<Inner, 2> pair{};
  std::vector<int> list;
  Rng rng;
  float small = 0;
};

template <typename V>
void Fields(V& v, Outer& s) {
  v(s.count, s.key, s.colour, s.pair, s.list, s.rng, s.small);
}

std::string Encode(const Inner& value) {
  ByteWriter w;
  FieldWriter(&w, 1)(value);
  return w.bytes();
}

TEST(FieldWriterTest, BytesAreTheFieldsNotTheMemoryLayout) {
  // bool: one byte; double: 8 bytes little-endian; no padding between them (sizeof(Inner) is 16)
  Inner v{true, 1.5};
  const std::string b = Encode(v);
  ASSERT_EQ(b.size(), 9u);
  EXPECT_EQ(b[0], 1);
  double x;
  std::memcpy(&x, b.data() + 1, 8);
  EXPECT_EQ(x, 1.5);
}

TEST(FieldWriterTest, EveryKindOfFieldSurvivesARoundTrip) {
  Outer a;
  a.count = -42;
  a.key = 0xfedcba9876543210ULL;  // above INT64_MAX: kept bit for bit
  a.colour = Colour::kBlue;
  a.pair = {Inner{true, -0.1}, Inner{false, 1e300}};
  a.list = {3, 1, 4, 1, 5};
  a.rng.Seed(99);
  a.rng.Next();
  a.small = 0.3f;
  ByteWriter w;
  FieldWriter(&w, 1)(a);
  // 8 + 8 + 8 + (8 + 2 * 9) + (8 + 5 * 8) + (8 + 4 * 8) + 8
  EXPECT_EQ(w.bytes().size(), 8u + 8 + 8 + 26 + 48 + 40 + 8);
  ByteReader r(w.bytes(), "test");
  Outer b;
  FieldReader(&r, 1)(b);
  EXPECT_TRUE(r.done());
  EXPECT_EQ(b.count, a.count);
  EXPECT_EQ(b.key, a.key);
  EXPECT_EQ(b.colour, a.colour);
  EXPECT_EQ(b.pair[0].flag, true);
  EXPECT_EQ(b.pair[0].x, -0.1);
  EXPECT_EQ(b.pair[1].x, 1e300);
  EXPECT_EQ(b.list, a.list);
  EXPECT_EQ(b.rng.state(), a.rng.state());
  EXPECT_EQ(b.rng.Next(), a.rng.Next());
  EXPECT_EQ(b.small, a.small);
}

TEST(FieldReaderTest, MalformedBytesAreRefused) {
  const std::string good = Encode(Inner{true, 2});
  Inner out;
  // ends early
  std::string cut = good.substr(0, 5);
  ByteReader r1(cut, "a test state");
  try {
    FieldReader(&r1, 1)(out);
    ADD_FAILURE() << "read a truncated state";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a test state: malformed"), std::string::npos);
  }
  // a bool that is neither 0 nor 1
  std::string bad_bool = good;
  bad_bool[0] = 2;
  ByteReader r2(bad_bool, "test");
  EXPECT_THROW(FieldReader(&r2, 1)(out), std::invalid_argument);
  // an array of another length than the type's
  ByteWriter w;
  FieldWriter(&w, 1)(std::array<int, 3>{1, 2, 3});
  ByteReader r3(w.bytes(), "test");
  std::array<int, 2> two{};
  EXPECT_THROW(FieldReader(&r3, 1)(two), std::invalid_argument);
  // a vector longer than the bytes left
  ByteWriter v;
  v.Put<uint64_t>(1000000);
  ByteReader r4(v.bytes(), "test");
  std::vector<double> many;
  EXPECT_THROW(FieldReader(&r4, 1)(many), std::invalid_argument);
}

}  // namespace
}  // namespace hrc
