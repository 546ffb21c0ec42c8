#include "hrc/base/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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

// writes `bytes` to `path` (created or truncated) and flushes it to the device; returns 0 or
// the error (the file is removed on an error)
int WriteAndSync(const std::string& path, std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  auto fail = [&](int error, bool open) {
    if (open) ::close(fd);
    ::unlink(path.c_str());
    return error;
  };
  // write everything, then flush to the device: a full disk shows up here, not after the rename
  const char* data = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail(n < 0 ? errno : ENOSPC, true);
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) return fail(errno, true);
  if (::close(fd) != 0) return fail(errno, false);
  return 0;
}

// flushes the file (or folder) at `path` to the device; returns 0 or the error
int SyncPath(const std::string& path, bool folder) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | (folder ? O_DIRECTORY : 0));
  if (fd < 0) return errno;
  const int error = ::fsync(fd) != 0 ? errno : 0;
  ::close(fd);
  return error;
}

}  // namespace

// Commit's fallback when the file system cannot exchange two names (renameat2 RENAME_EXCHANGE):
// a hard link (or a copy) of the old target is kept until every output is in place. Tests set it
// to run the fallback on any file system.
namespace file_io_internal {
bool g_exchange_disabled = false;
}  // namespace file_io_internal

namespace {

// whether renameat2 failed because the file system cannot exchange names (not for another reason)
bool CannotExchange(int error) {
  return error == EINVAL || error == ENOSYS || error == EOPNOTSUPP || error == ENOTSUP;
}

}  // namespace

void WriteFileAtomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  if (const int error = WriteAndSync(tmp, bytes)) {
    throw IoError(path + ": cannot write (" + Reason(error) + ")");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw IoError(path + ": cannot write (" + Reason(error) + ")");
  }
}

OutputSet::~OutputSet() {
  if (committed_) return;
  for (const Output& o : outputs_) ::unlink(o.temp.c_str());
}

void OutputSet::Write(const std::string& target, std::string_view bytes) {
  const std::string temp = Stage(target);
  if (const int error = WriteAndSync(temp, bytes)) {
    // nothing is staged for the target any more
    for (size_t i = 0; i < outputs_.size(); ++i) {
      if (outputs_[i].temp == temp) outputs_.erase(outputs_.begin() + static_cast<long>(i));
    }
    throw IoError(target + ": cannot write (" + Reason(error) + ")");
  }
  for (Output& o : outputs_) {
    if (o.temp == temp) o.synced = true;
  }
}

std::string OutputSet::Stage(const std::string& target) {
  if (committed_) throw std::logic_error("OutputSet: staging " + target + " after Commit");
  if (target.empty()) throw IoError("cannot write an output without a file name");
  const std::string temp = target + ".tmp";
  ::unlink(temp.c_str());  // a stale temporary file (of a killed writer) is not this output
  // the same file under another spelling is the same output
  std::error_code ec;
  const fs::path key = fs::absolute(target, ec).lexically_normal();
  for (Output& o : outputs_) {
    if (o.target == target || (!ec && fs::absolute(o.target, ec).lexically_normal() == key)) {
      ::unlink(o.temp.c_str());
      o.target = target;
      o.temp = temp;
      o.synced = false;
      return temp;
    }
  }
  outputs_.push_back({target, temp, false});
  return temp;
}

std::vector<std::string> OutputSet::targets() const {
  std::vector<std::string> out;
  for (const Output& o : outputs_) out.push_back(o.target);
  return out;
}

void OutputSet::Commit() {
  if (committed_) throw std::logic_error("OutputSet: committed twice");
  // a failure removes every temporary file (the destructor would too) and leaves the set empty
  auto fail = [&](const std::string& message) {
    for (const Output& o : outputs_) ::unlink(o.temp.c_str());
    outputs_.clear();
    throw IoError(message);
  };
  // every output is staged and on the device, and no target is a folder, before any is replaced
  for (const Output& o : outputs_) {
    struct stat st;
    if (::lstat(o.temp.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
      fail(o.target + ": cannot write (its writer made no file " + o.temp + ")");
    }
    if (!o.synced) {
      if (const int error = SyncPath(o.temp, false)) {
        fail(o.target + ": cannot write (" + Reason(error) + ")");
      }
    }
    if (::stat(o.target.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
      fail(o.target + ": cannot write (" + Reason(EISDIR) + ")");
    }
  }
  // how each target was replaced, to undo it
  enum class How { kNew, kExchanged, kBackedUp };
  struct Replaced {
    const Output* output;
    How how;
    std::string backup;  // kBackedUp: the old target
  };
  std::vector<Replaced> done;
  for (const Output& o : outputs_) {
    Replaced r{&o, How::kNew, ""};
    int error = 0;
    struct stat st;
    bool exists = ::lstat(o.target.c_str(), &st) == 0;
    if (exists) {
      // the new file takes the target's name and the old one the temporary's, in one step
      if (!file_io_internal::g_exchange_disabled &&
          ::renameat2(AT_FDCWD, o.temp.c_str(), AT_FDCWD, o.target.c_str(), RENAME_EXCHANGE) == 0) {
        r.how = How::kExchanged;
      } else if (file_io_internal::g_exchange_disabled || CannotExchange(errno)) {
        // the old target is kept under a second name until the set is in place
        r.how = How::kBackedUp;
        r.backup.assign(o.temp).append(".old");
        ::unlink(r.backup.c_str());
        if (::link(o.target.c_str(), r.backup.c_str()) != 0) {
          std::error_code ec;
          fs::copy_file(o.target, r.backup, fs::copy_options::overwrite_existing, ec);
          error = ec ? ec.value() : SyncPath(r.backup, false);
        }
        if (error == 0 && std::rename(o.temp.c_str(), o.target.c_str()) != 0) error = errno;
        if (error != 0) ::unlink(r.backup.c_str());
      } else if (errno == ENOENT) {
        exists = false;  // the target went away meanwhile
      } else {
        error = errno;
      }
    }
    if (!exists && std::rename(o.temp.c_str(), o.target.c_str()) != 0) error = errno;
    if (error != 0) {
      // undo, newest first: each replaced target gets its old content back
      std::string lost;
      for (auto it = done.rbegin(); it != done.rend(); ++it) {
        const Output& d = *it->output;
        int undone = 0;
        switch (it->how) {
          case How::kNew:
            undone = ::unlink(d.target.c_str());
            break;
          case How::kExchanged:
            undone =
                ::renameat2(AT_FDCWD, d.temp.c_str(), AT_FDCWD, d.target.c_str(), RENAME_EXCHANGE);
            break;
          case How::kBackedUp:
            undone = std::rename(it->backup.c_str(), d.target.c_str());
            break;
        }
        if (undone != 0) lost += (lost.empty() ? "" : ", ") + d.target + " (" + Reason(errno) + ")";
        if (it->how == How::kBackedUp) ::unlink(it->backup.c_str());
      }
      fail(o.target + ": cannot write (" + Reason(error) + "); " +
           (done.empty()   ? std::string("no output was replaced")
            : lost.empty() ? std::string("the outputs replaced before it were restored")
                           : "could not restore " + lost));
    }
    done.push_back(std::move(r));
  }
  // in place: the old contents go, and the folders' new entries reach the device
  std::vector<std::string> folders;
  for (const Replaced& r : done) {
    if (r.how == How::kExchanged) ::unlink(r.output->temp.c_str());
    if (r.how == How::kBackedUp) ::unlink(r.backup.c_str());
    const fs::path parent = fs::path(r.output->target).parent_path();
    const std::string folder = parent.empty() ? std::string(".") : parent.string();
    if (std::find(folders.begin(), folders.end(), folder) == folders.end()) {
      folders.push_back(folder);
    }
  }
  for (const std::string& folder : folders) SyncPath(folder, true);
  committed_ = true;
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
