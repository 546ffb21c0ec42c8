// Files the toolkit reads and writes: atomic writes that never leave partial output, sets of
// outputs replaced together, output paths checked before the work starts, an exclusive lock on
// a run folder, and a stable checksum.
#ifndef HRC_BASE_FILE_IO_H_
#define HRC_BASE_FILE_IO_H_

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hrc {

// Thrown when a file cannot be read or written (missing, unreadable, disk full, no permission);
// the message names the file and the system's reason.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown when a run folder is locked by another process; the message names the folder.
class BusyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes `bytes` to `path` atomically: to PATH.tmp, flushed to disk, then renamed over `path`.
// On any failure (e.g. a full disk) the temporary file is removed, `path` keeps its old content
// and IoError names the file and the reason.
void WriteFileAtomic(const std::string& path, std::string_view bytes);

// The outputs of one command, replaced together: all of them, or none. Each output is staged
// in a temporary file beside its target (TARGET.tmp), either written and flushed to disk by
// Write, or made by a writer of its own (gnuplot, ffmpeg) at the path Stage returns. Commit
// replaces the targets only once every output is staged; if a replacement fails midway, the
// targets already replaced get their old content back, so that no target changes. An OutputSet
// destroyed without a successful Commit (an error on the way) removes its temporary files and
// leaves every target as it was. Not thread-safe: one thread stages and commits a set.
class OutputSet {
 public:
  OutputSet() = default;
  // Removes the temporary files of a set that was not committed.
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Stages `bytes` as the new content of `target`: writes them to its temporary file and
  // flushes it to disk (a full disk shows up here). Throws IoError naming `target` and the
  // reason; the target is untouched. Staging a target again replaces what was staged for it.
  void Write(const std::string& target, std::string_view bytes);

  // Returns the path of the temporary file that a writer of its own (a plot, a video) writes
  // the new content of `target` to; Commit flushes the file found there to disk and puts it in
  // place. A stale file at that path is removed first.
  std::string Stage(const std::string& target);

  // Replaces every staged target by its temporary file, in staging order, and flushes the
  // folders. Throws IoError naming the output that could not be staged (e.g. a writer of its own
  // made no file) or replaced, and the reason; then no target has changed and the temporary
  // files are removed. Commit of an empty set does nothing; a set is committed once.
  void Commit();

  // The targets staged so far, in staging order.
  std::vector<std::string> targets() const;

 private:
  struct Output {
    std::string target, temp;
    bool synced = false;  // written and flushed by Write (else made by another writer)
  };
  std::vector<Output> outputs_;
  bool committed_ = false;
};

// The largest file ReadFile reads unless told otherwise (1 GiB).
constexpr size_t kMaxReadBytes = size_t(1) << 30;

// Returns the content of the regular file at `path`. Throws IoError naming `what` (e.g.
// "config file") if it is missing, unreadable, larger than `max_bytes`, or not a regular file
// (a directory, FIFO, socket or device: refused before it is opened, so a FIFO never blocks);
// a loop of symbolic links is named as such. Every input file of the toolkit is read here.
std::string ReadFile(const std::string& path, const std::string& what = "file",
                     size_t max_bytes = kMaxReadBytes);

// What a path names, symbolic links followed (never throws).
enum class PathKind {
  kMissing,   // nothing there (or a dangling link)
  kFile,      // a regular file
  kFolder,    // a directory
  kSpecial,   // a FIFO, socket or device
  kLinkLoop,  // a loop of symbolic links
  kUnusable,  // cannot be examined (e.g. no permission on a parent folder)
};
PathKind KindOfPath(const std::string& path);

// Checks, before any work is done, that `path` can be written as the output of `option` (e.g.
// "--csv"): creates its missing parent folders and probes that a file can be created beside it.
// Throws IoError ("--csv out/x.csv: ...") if `path` is a directory or cannot be created.
void PrepareOutputFile(const std::string& option, const std::string& path);

// An exclusive advisory lock (flock) on a file, held for the lifetime of the object and released
// by the kernel if the process dies, so a killed run never leaves a stale lock.
class FileLock {
 public:
  // Locks `path` (created if missing). Throws BusyError naming `owner_hint` (what holds the lock,
  // e.g. the run folder) if another process holds it, IoError if it cannot be created.
  FileLock(const std::string& path, const std::string& owner_hint);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};

// Returns the 64-bit FNV-1a hash of `bytes` continued from `hash` (stable across builds and
// machines; used for checkpoint checksums and config hashes).
uint64_t Fnv1a64(std::string_view bytes, uint64_t hash = 0xcbf29ce484222325ULL);

// Returns `hash` as 16 lowercase hex digits.
std::string HexDigest(uint64_t hash);

}  // namespace hrc

#endif  // HRC_BASE_FILE_IO_H_
