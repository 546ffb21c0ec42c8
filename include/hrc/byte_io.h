// Binary writing and reading of plain values, for saving states into checkpoints. The format is
// this build's memory layout: bytes are read back only by the same build (checked by the
// callers' format tags and sizes).
#ifndef HRC_BYTE_IO_H_
#define HRC_BYTE_IO_H_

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
  // Returns whether every byte was read.
  bool done() const { return at_ == bytes_.size(); }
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

}  // namespace hrc

#endif  // HRC_BYTE_IO_H_
