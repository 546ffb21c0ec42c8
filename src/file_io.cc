#include "hrc/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hrc {
namespace {

namespace fs = std::filesystem;

std::string Reason(int error) { return std::strerror(error); }

}  // namespace

void WriteFileAtomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  auto fail = [&](int error, int fd) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    throw IoError(path + ": cannot write (" + Reason(error) + ")");
  };
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path + ": cannot write (" + Reason(errno) + ")");
  // write everything, then flush to the device: a full disk shows up here, not after the rename
  const char* data = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : ENOSPC, fd);
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) fail(errno, fd);
  if (::close(fd) != 0) fail(errno, -1);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail(errno, -1);
}

std::string ReadFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(path + ": cannot read " + what + " (a directory)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot read " + what + " (" + Reason(errno) + ")");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw IoError(path + ": cannot read " + what);
  return s.str();
}

void PrepareOutputFile(const std::string& option, const std::string& path) {
  const std::string where = option + " " + path;
  if (path.empty()) throw IoError(option + ": needs a file name");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(where + ": is a directory, expected a file name");
  fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) throw IoError(where + ": cannot create its folder (" + ec.message() + ")");
  }
  // probe: the real write goes to PATH.tmp first, so that is what must be creatable
  const std::string probe = path + ".tmp";
  int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return;  // a leftover of a killed writer: it will be overwritten
    throw IoError(where + ": cannot be written (" + Reason(errno) + ")");
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

FileLock::FileLock(const std::string& path, const std::string& owner_hint) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IoError(path + ": cannot create lock file (" + Reason(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    if (error == EWOULDBLOCK) {
      throw BusyError(owner_hint + " is in use by another process (lock " + path +
                      "); wait for it to finish or choose another folder");
    }
    throw IoError(path + ": cannot lock (" + Reason(error) + ")");
  }
  // the holder's pid, for a user looking at the folder
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    ssize_t ignored = ::write(fd_, pid.data(), pid.size());
    (void)ignored;
  }
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

uint64_t Fnv1a64(std::string_view bytes, uint64_t hash) {
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

std::string HexDigest(uint64_t hash) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(hash));
  return buf;
}

}  // namespace hrc
