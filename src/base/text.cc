#include "hrc/base/text.h"

#include <cstdio>
#include <sstream>

namespace hrc {
namespace {

// the length of the valid UTF-8 sequence at `at` (0 if it is not one)
size_t Utf8Length(std::string_view s, size_t at) {
  const unsigned char c = static_cast<unsigned char>(s[at]);
  size_t n = 0;
  unsigned min = 0;
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2, min = 0x80;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3, min = 0x800;
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4, min = 0x10000;
  } else {
    return 0;
  }
  if (at + n > s.size()) return 0;
  unsigned code = c & (0x7f >> n);
  for (size_t k = 1; k < n; ++k) {
    const unsigned char t = static_cast<unsigned char>(s[at + k]);
    if ((t & 0xc0) != 0x80) return 0;
    code = (code << 6) | (t & 0x3f);
  }
  // no overlong forms, no surrogates, nothing past U+10FFFF
  if (code < min || (code >= 0xd800 && code <= 0xdfff) || code > 0x10ffff) return 0;
  return n;
}

}  // namespace

std::string PrintableLine(std::string_view text, size_t max_bytes) {
  std::string out;
  out.reserve(text.size());
  for (size_t at = 0; at < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[at]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      ++at;
      continue;
    }
    const size_t n = c >= 0x80 ? Utf8Length(text, at) : 0;
    if (n > 0) {
      out.append(text.substr(at, n));
      at += n;
      continue;
    }
    char hex[8];
    std::snprintf(hex, sizeof(hex), "\\x%02x", c);
    out += hex;
    ++at;
  }
  if (out.size() <= max_bytes || max_bytes < 64) return out;
  // keep the start and the end, cut on character boundaries (never inside a UTF-8 sequence)
  const size_t tail = max_bytes / 4, head = max_bytes - tail - 40;
  auto boundary = [&](size_t at) {
    while (at > 0 && (static_cast<unsigned char>(out[at]) & 0xc0) == 0x80) --at;
    return at;
  };
  const size_t head_end = boundary(head), tail_start = boundary(out.size() - tail);
  return out.substr(0, head_end) + " ... [" + std::to_string(tail_start - head_end) +
         " bytes cut] ... " + out.substr(tail_start);
}

std::string TrimBlanks(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(TrimBlanks(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

void ForEachCsvLine(const std::string& text,
                    const std::function<void(int, const std::vector<std::string>&)>& visit) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string trimmed = TrimBlanks(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    visit(line_no, SplitCsvLine(trimmed));
  }
}

}  // namespace hrc
