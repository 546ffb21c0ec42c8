// Binary writing and reading of values, for saving states into checkpoints: plain bytes
// (ByteWriter/ByteReader), and on top of them the field-by-field encoding of states
// (FieldWriter/FieldReader), which does not depend on the build's memory layout.
#ifndef HRC_BASE_BYTE_IO_H_
#define HRC_BASE_BYTE_IO_H_

#include <array>
#include <cstdint>
#include <cstdio>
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
  // Returns what the bytes are, as the errors name them.
  const std::string& what() const { return what_; }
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

// The one versioning scheme of every byte format (the table of them: hrc/base/formats.h). A
// format's bytes open with its tag (8 bytes, an ASCII name and generation); today's tag is
// followed, where the format has one, by its field-list version (4 bytes), the `V` of
// FieldWriter/FieldReader. A tag of an older generation is read by that generation's legacy
// reader (listed in the format's `legacy`). Anything else is refused by one message that names the
// format, the tag or version found and the ones this build reads.

// An older layout of a format that this build still reads: its tag, the revision that wrote it
// and the function that reads it.
struct LegacyLayout {
  uint64_t tag = 0;
  const char* written_by = "";  // the revision (and what it held), for the error messages
  const char* reader = "";      // the legacy reader, for the reader of the code
};

// One byte format: its name, today's tag and field-list versions, and its legacy layouts.
struct ByteFormat {
  const char* name = "";                 // as in the error messages: "twin state"
  uint64_t tag = 0;                      // today's tag
  uint32_t version = 0;                  // the field-list version this build writes (0: none)
  uint32_t oldest = 0;                   // the oldest field-list version this build reads
  const LegacyLayout* legacy = nullptr;  // the older tags this build reads
  size_t n_legacy = 0;
};

// Returns a tag as its ASCII name where its bytes are printable ("HRCRUN03"), else in hex.
inline std::string TagName(uint64_t tag) {
  std::string name;
  for (int k = 7; k >= 0; --k) {
    const char c = static_cast<char>((tag >> (8 * k)) & 0xff);
    if (c < 0x20 || c > 0x7e) {
      char hex[19];
      std::snprintf(hex, sizeof(hex), "0x%016llx", static_cast<unsigned long long>(tag));
      return hex;
    }
    name += c;
  }
  return name;
}

// Returns the error message for bytes of `format` that open with `tag` and, for today's tag,
// field-list `version`: it names the format, what was found and every tag and version this
// build reads. It opens with `what` (the reader's name for the bytes, "file.pt: run state"), and
// with the format's name after it unless `what` ends with it.
inline std::string FormatRefusal(const ByteFormat& format, uint64_t tag, int64_t version,
                                 const std::string& what = "") {
  std::string found = tag == format.tag && format.version > 0
                          ? "tag " + TagName(tag) + " version " + std::to_string(version)
                          : "tag " + TagName(tag);
  std::string reads = "tag " + TagName(format.tag);
  if (format.version > 0) {
    reads += format.oldest == format.version ? " version " + std::to_string(format.version)
                                             : " versions " + std::to_string(format.oldest) +
                                                   " to " + std::to_string(format.version);
  }
  for (size_t k = 0; k < format.n_legacy; ++k) reads += ", tag " + TagName(format.legacy[k].tag);
  const std::string name = format.name;
  const bool named =
      what.size() >= name.size() && what.compare(what.size() - name.size(), name.size(), name) == 0;
  const std::string prefix = what.empty() ? name : named ? what : what + ": " + name;
  return prefix + " " + found +
         " is not a format this build reads (newer, or not HRC Twin's); it reads " + reads;
}

// Writes the tag of `format`.
inline void PutFormatTag(const ByteFormat& format, ByteWriter* w) { w->Put(format.tag); }

// Writes the field-list version of `format`.
inline void PutFormatVersion(const ByteFormat& format, ByteWriter* w) {
  w->Put<uint32_t>(format.version);
}

// Writes the header of `format`: its tag and its field-list version.
inline void PutFormatHeader(const ByteFormat& format, ByteWriter* w) {
  PutFormatTag(format, w);
  PutFormatVersion(format, w);
}

// Reads a tag of `format`: returns -1 for today's tag, else the index of the legacy layout in
// format.legacy. Throws std::invalid_argument (FormatRefusal) for any other tag.
inline int GetFormatTag(const ByteFormat& format, ByteReader* r) {
  const uint64_t tag = r->Get<uint64_t>();
  if (tag == format.tag) return -1;
  for (size_t k = 0; k < format.n_legacy; ++k) {
    if (format.legacy[k].tag == tag) return static_cast<int>(k);
  }
  throw std::invalid_argument(FormatRefusal(format, tag, 0, r->what()));
}

// Checks a field-list version of `format` read from elsewhere (a checkpoint's tensor), `what`
// naming the bytes in the error. Throws std::invalid_argument (FormatRefusal) if this build does
// not read it.
inline void CheckFormatVersion(const ByteFormat& format, int64_t version,
                               const std::string& what = "") {
  if (version < format.oldest || version > format.version) {
    throw std::invalid_argument(FormatRefusal(format, format.tag, version, what));
  }
}

// Reads the field-list version of `format` (after today's tag) and returns it. Throws
// std::invalid_argument (FormatRefusal) for a version this build does not read.
inline uint32_t GetFormatVersion(const ByteFormat& format, ByteReader* r) {
  const uint32_t version = r->Get<uint32_t>();
  CheckFormatVersion(format, version, r->what());
  return version;
}

}  // namespace hrc

#endif  // HRC_BASE_BYTE_IO_H_
