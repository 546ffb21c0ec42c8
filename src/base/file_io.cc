#include "hrc/base/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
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

// what kind of file a stat() mode is, in words
std::string DescribeFileType(unsigned mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "a special file";
}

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

PathKind KindOfPath(const std::string& path) {
  struct stat st;
  if (path.empty()) return PathKind::kMissing;
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ELOOP) return PathKind::kLinkLoop;
    return errno == ENOENT || errno == ENOTDIR ? PathKind::kMissing : PathKind::kUnusable;
  }
  if (S_ISREG(st.st_mode)) return PathKind::kFile;
  if (S_ISDIR(st.st_mode)) return PathKind::kFolder;
  return PathKind::kSpecial;
}

std::string ReadFile(const std::string& path, const std::string& what, size_t max_bytes) {
  if (path.empty()) throw IoError("cannot read " + what + ": empty path");
  // refuse what is not a regular file before opening it: open() of a FIFO waits for a writer
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    const int error = errno;
    if (error == ELOOP) {
      throw IoError(path + ": cannot read " + what +
                    " (a loop of symbolic links: the link never reaches a file)");
    }
    throw IoError(path + ": cannot read " + what + " (" + Reason(error) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    throw IoError(path + ": cannot read " + what + " (" + DescribeFileType(st.st_mode) +
                  (S_ISDIR(st.st_mode) ? ")" : ", not a regular file)"));
  }
  if (static_cast<uint64_t>(st.st_size) > max_bytes) {
    throw IoError(path + ": cannot read " + what + " (" + std::to_string(st.st_size) +
                  " bytes, over the limit of " + std::to_string(max_bytes) + ")");
  }
  // O_NONBLOCK: a file swapped for a FIFO since the check cannot block the open
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw IoError(path + ": cannot read " + what + " (" + Reason(errno) + ")");
  struct stat opened;
  if (::fstat(fd, &opened) != 0 || !S_ISREG(opened.st_mode)) {
    ::close(fd);
    throw IoError(path + ": cannot read " + what + " (not a regular file)");
  }
  std::string text;
  char buf[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      throw IoError(path + ": cannot read " + what + " (" + Reason(error) + ")");
    }
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
    if (text.size() > max_bytes) {
      ::close(fd);
      throw IoError(path + ": cannot read " + what + " (over the limit of " +
                    std::to_string(max_bytes) + " bytes)");
    }
  }
  ::close(fd);
  return text;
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
