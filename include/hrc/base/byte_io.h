// Binary writing and reading of values, for saving states into checkpoints: plain bytes
// (ByteWriter/ByteReader), and on top of them the field-by-field encoding of states
// (FieldWriter/FieldReader), which does not depend on the build's memory layout.
#ifndef HRC_BASE_BYTE_IO_H_
#define HRC_BASE_BYTE_IO_H_

#include <array>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace hrc {

// Appends values to a byte string.
class ByteWriter {
 public:
  // Appends the bytes of `value` (a trivially copyable type).
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  // Appends the size of `values` and their bytes.
  template <typename T>
  void PutVector(const std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    Put<uint64_t>(values.size());
    if (values.empty()) return;  // data() may be null
    bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// Reads values back in the order they were written. Throws std::invalid_argument naming `what`
// when the bytes end early.
class ByteReader {
 public:
  ByteReader(const std::string& bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {}

  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    Need(sizeof(T));
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  template <typename T>
  std::vector<T> GetVector() {
    const uint64_t n = Get<uint64_t>();
    if (n > (bytes_.size() - at_) / sizeof(T)) Fail();
    std::vector<T> values(n);
    if (n > 0)
      std::memcpy(values.data(), bytes_.data() + at_, n * sizeof(T));  // data() may be null
    at_ += n * sizeof(T);
    return values;
  }
  // Returns whether every byte was read, and how many are left.
  bool done() const { return at_ == bytes_.size(); }
  size_t left() const { return bytes_.size() - at_; }
  // Throws the error for malformed bytes.
  [[noreturn]] void Fail() const {
    throw std::invalid_argument(what_ + ": malformed or from another build of HRC Twin");
  }

 private:
  void Need(size_t n) const {
    if (n > bytes_.size() - at_) Fail();
  }
  const std::string& bytes_;
  std::string what_;
  size_t at_ = 0;
};

// The field-by-field encoding of states. Every struct that is part of a state lists its fields
// once, next to its definition, in a function template found by argument-dependent lookup:
//
//   template <typename V>
//   void Fields(V& v, BoxSlot& s) { v(s.present, s.fill, s.type, s.closed); }
//
// FieldWriter and FieldReader walk these lists: bool as one byte, every integer and enum as 8
// bytes, every floating-point value as a double (exact), a std::array or std::vector as its
// element count and elements, a type with state()/set_state() (an Rng) through them, and any
// other type through its Fields. All little-endian, as on every machine HRC Twin builds for;
// nothing depends on padding, member order in memory or sizeof, so bytes survive a recompile.
// A reader checks array counts against the type's. Adding a field later means a new format
// version whose reader gives the field its default for older bytes (v.version()).

template <typename T>
struct IsStdArray : std::false_type {};
template <typename T, size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};
template <typename T>
struct IsStdVector : std::false_type {};
template <typename T, typename A>
struct IsStdVector<std::vector<T, A>> : std::true_type {};
template <typename T>
concept HasStateAccess = requires(T t) {
  t.set_state(t.state());
};

// Writes values field by field (see above).
class FieldWriter {
 public:
  explicit FieldWriter(ByteWriter* out, uint32_t version) : out_(out), version_(version) {}
  uint32_t version() const { return version_; }

  template <typename... T>
  void operator()(const T&... values) {
    (Write(values), ...);
  }

 private:
  template <typename T>
  void Write(const T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      out_->Put<uint8_t>(v ? 1 : 0);
    } else if constexpr (std::is_enum_v<T> || std::is_integral_v<T>) {
      out_->Put<int64_t>(static_cast<int64_t>(v));
    } else if constexpr (std::is_floating_point_v<T>) {
      out_->Put<double>(static_cast<double>(v));
    } else if constexpr (IsStdArray<T>::value || IsStdVector<T>::value) {
      out_->Put<uint64_t>(v.size());
      for (const auto& x : v) Write(x);
    } else if constexpr (HasStateAccess<T>) {
      Write(v.state());
    } else {
      Fields(*this, const_cast<T&>(v));  // a field list only reads through a writer
    }
  }
  ByteWriter* out_;
  uint32_t version_;
};

// Reads values field by field (see above); throws std::invalid_argument naming what the reader
// reads when the bytes end early or an array count differs from the type's.
class FieldReader {
 public:
  FieldReader(ByteReader* in, uint32_t version) : in_(in), version_(version) {}
  uint32_t version() const { return version_; }

  template <typename... T>
  void operator()(T&... values) {
    (Read(values), ...);
  }

 private:
  template <typename T>
  void Read(T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      const uint8_t b = in_->Get<uint8_t>();
      if (b > 1) in_->Fail();
      v = b == 1;
    } else if constexpr (std::is_enum_v<T> || std::is_integral_v<T>) {
      v = static_cast<T>(in_->Get<int64_t>());
    } else if constexpr (std::is_floating_point_v<T>) {
      v = static_cast<T>(in_->Get<double>());
    } else if constexpr (IsStdArray<T>::value) {
      if (in_->Get<uint64_t>() != v.size()) in_->Fail();
      for (auto& x : v) Read(x);
    } else if constexpr (IsStdVector<T>::value) {
      const uint64_t n = in_->Get<uint64_t>();
      if (n > in_->left()) in_->Fail();  // each element takes at least one byte
      v.resize(n);
      for (auto& x : v) Read(x);
    } else if constexpr (HasStateAccess<T>) {
      auto state = v.state();
      Read(state);
      v.set_state(state);
    } else {
      Fields(*this, v);
    }
  }
  ByteReader* in_;
  uint32_t version_;
};

}  // namespace hrc

#endif  // HRC_BASE_BYTE_IO_H_
