#include "hrc/base/file_io.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace hrc {
namespace file_io_internal {
extern bool g_exchange_disabled;  // file_io.cc: Commit keeps backups instead of exchanging names
}  // namespace file_io_internal
namespace {

namespace fs = std::filesystem;

std::string Dir(const std::string& name) {
  std::string dir = testing::TempDir() + "/file_io_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Content(const std::string& path) { return ReadFile(path); }

// runs `body` in a forked child; returns its exit code (the child must not return)
template <typename F>
int InChild(F body) {
  pid_t pid = fork();
  if (pid == 0) _exit(body());
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

TEST(FileIoTest, WriteFileAtomicReplacesTheFile) {
  std::string path = Dir("write") + "/a.txt";
  WriteFileAtomic(path, "first");
  WriteFileAtomic(path, "second, longer");
  EXPECT_EQ(Content(path), "second, longer");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  WriteFileAtomic(path, "");
  EXPECT_EQ(Content(path), "");
}

TEST(FileIoTest, FailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
  // an injected writer failure: a file size limit makes write() fail with EFBIG mid-file
  std::string path = Dir("limit") + "/a.txt";
  WriteFileAtomic(path, "old");
  int code = InChild([&] {
    signal(SIGXFSZ, SIG_IGN);
    rlimit limit{1000, 1000};
    setrlimit(RLIMIT_FSIZE, &limit);
    try {
      WriteFileAtomic(path, std::string(5000, 'x'));
    } catch (const IoError& e) {
      const std::string m = e.what();
      return m.find(path + ": cannot write (File too large)") == 0 ? 0 : 2;
    }
    return 1;
  });
  EXPECT_EQ(code, 0);
  EXPECT_EQ(Content(path), "old");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(FileIoTest, WriteIntoAMissingFolderNamesTheFile) {
  try {
    WriteFileAtomic("/nonexistent/folder/a.txt", "x");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/folder/a.txt: cannot write (No such file or directory)");
  }
}

TEST(FileIoTest, ReadFileRefusesFoldersAndMissingFiles) {
  std::string dir = Dir("read");
  EXPECT_THROW(ReadFile(dir, "config file"), IoError);
  try {
    ReadFile(dir + "/missing.yaml", "config file");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              dir + "/missing.yaml: cannot read config file (No such file or directory)");
  }
}

TEST(FileIoTest, PrepareOutputFileCreatesFoldersAndRefusesTheImpossible) {
  std::string dir = Dir("prepare");
  PrepareOutputFile("--csv", dir + "/a/b/c.csv");
  EXPECT_TRUE(fs::is_directory(dir + "/a/b"));
  EXPECT_FALSE(fs::exists(dir + "/a/b/c.csv"));  // the probe is removed
  EXPECT_FALSE(fs::exists(dir + "/a/b/c.csv.tmp"));
  try {
    PrepareOutputFile("--out", dir);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), "--out " + dir + ": is a directory, expected a file name");
  }
  std::ofstream(dir + "/file") << "x";
  try {
    PrepareOutputFile("--json", dir + "/file/x.json");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--json " + dir + "/file/x.json: cannot", 0), 0u)
        << e.what();
  }
}

TEST(FileIoTest, FileLockIsExclusiveAcrossProcessesAndFreedOnExit) {
  std::string path = Dir("lock") + "/.lock";
  {
    FileLock lock(path, "run folder x");
    // another process cannot take it
    int code = InChild([&] {
      try {
        FileLock second(path, "run folder x");
      } catch (const BusyError& e) {
        return std::string(e.what()).find("run folder x is in use by another process") == 0 ? 0 : 2;
      }
      return 1;
    });
    EXPECT_EQ(code, 0);
  }
  // released with the object; a killed holder releases it too
  int code = InChild([&] {
    FileLock held(path, "x");
    raise(SIGKILL);
    return 0;
  });
  EXPECT_EQ(code, 100 + SIGKILL);
  EXPECT_NO_THROW(FileLock again(path, "x"));
}

// writes `text` to `path` (a test's own setup, not the code under test)
void Put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// the names in folder `dir`, sorted, space-separated
std::string Listing(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : " ") + n;
  return s;
}

TEST(FileIoTest, OutputSetReplacesEveryTargetOnlyAtCommit) {
  const std::string dir = Dir("set_commit");
  Put(dir + "/a.json", "old a");
  {
    OutputSet out;
    out.Write(dir + "/a.json", "new a");
    out.Write(dir + "/./b.csv", "first b");  // missing until committed
    out.Write(dir + "/b.csv", "new b");      // the same file: staged again
    // a writer of its own (gnuplot, ffmpeg) makes its file at the staged path
    Put(out.Stage(dir + "/c.png"), "png");
    EXPECT_EQ(out.targets().size(), 3u);
    // nothing is replaced before the commit
    EXPECT_EQ(Content(dir + "/a.json"), "old a");
    EXPECT_FALSE(fs::exists(dir + "/b.csv"));
    EXPECT_FALSE(fs::exists(dir + "/c.png"));
    out.Commit();
    EXPECT_THROW(out.Commit(), std::logic_error);
  }
  EXPECT_EQ(Content(dir + "/a.json"), "new a");
  EXPECT_EQ(Content(dir + "/b.csv"), "new b");
  EXPECT_EQ(Content(dir + "/c.png"), "png");
  EXPECT_EQ(Listing(dir), "a.json b.csv c.png");  // no temporary file or backup left
  OutputSet empty;
  EXPECT_NO_THROW(empty.Commit());
}

TEST(FileIoTest, OutputSetWithoutCommitLeavesEveryTargetAsItWas) {
  const std::string dir = Dir("set_abandon");
  Put(dir + "/a.json", "old a");
  {
    OutputSet out;
    out.Write(dir + "/a.json", "new a");
    Put(out.Stage(dir + "/b.mp4"), "video");
    // an error on the way: the set is destroyed without a commit
  }
  EXPECT_EQ(Content(dir + "/a.json"), "old a");
  EXPECT_EQ(Listing(dir), "a.json");
}

TEST(FileIoTest, OutputSetWhoseSecondWriteFailsReplacesNone) {
  // an injected writer failure: a file size limit makes write() fail with EFBIG on the second
  const std::string dir = Dir("set_write_fails");
  Put(dir + "/a.json", "old a");
  Put(dir + "/b.csv", "old b");
  int code = InChild([&] {
    signal(SIGXFSZ, SIG_IGN);
    rlimit limit{1000, 1000};
    setrlimit(RLIMIT_FSIZE, &limit);
    OutputSet out;
    out.Write(dir + "/a.json", "new a");
    try {
      out.Write(dir + "/b.csv", std::string(5000, 'x'));
    } catch (const IoError& e) {
      const std::string m = e.what();
      return m == dir + "/b.csv: cannot write (File too large)" ? 0 : 2;
    }
    return 1;
  });
  EXPECT_EQ(code, 0);
  EXPECT_EQ(Content(dir + "/a.json"), "old a");
  EXPECT_EQ(Content(dir + "/b.csv"), "old b");
  EXPECT_EQ(Listing(dir), "a.json b.csv");
}

TEST(FileIoTest, OutputSetRefusesToCommitAnOutputItsWriterDidNotMake) {
  const std::string dir = Dir("set_missing");
  Put(dir + "/a.json", "old a");
  OutputSet out;
  out.Write(dir + "/a.json", "new a");
  const std::string staged = out.Stage(dir + "/b.png");  // the plot failed: no file there
  EXPECT_EQ(staged, dir + "/b.png.tmp");
  try {
    out.Commit();
    FAIL();
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              dir + "/b.png: cannot write (its writer made no file " + staged + ")");
  }
  EXPECT_EQ(Content(dir + "/a.json"), "old a");
  EXPECT_EQ(Listing(dir), "a.json");
  // a folder where a target belongs is refused before any target is replaced
  fs::create_directories(dir + "/c.csv");
  OutputSet again;
  again.Write(dir + "/a.json", "new a");
  again.Write(dir + "/c.csv", "c");
  EXPECT_THROW(again.Commit(), IoError);
  EXPECT_EQ(Content(dir + "/a.json"), "old a");
  EXPECT_EQ(Listing(dir), "a.json c.csv");
}

// Runs `body` in a child in a private user and mount namespace (as `unshare -rm`) with `dir` a
// tmpfs of its own; returns the child's exit code, 77 if the namespace cannot be made here.
template <typename F>
int InPrivateTmpfs(const std::string& dir, F body) {
  return InChild([&] {
    const uid_t uid = getuid();
    const gid_t gid = getgid();
    if (unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) return 77;
    auto put = [](const char* file, const std::string& text) {
      const int fd = open(file, O_WRONLY);
      const bool ok = fd >= 0 && write(fd, text.data(), text.size()) == ssize_t(text.size());
      if (fd >= 0) close(fd);
      return ok;
    };
    put("/proc/self/setgroups", "deny");
    if (!put("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1") ||
        !put("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1")) {
      return 77;
    }
    if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
        mount("none", dir.c_str(), "tmpfs", 0, "size=1m") != 0) {
      return 77;
    }
    return body();
  });
}

// makes folder `dir` read-only (a bind mount of itself, remounted read-only); false if it cannot
bool MakeReadOnly(const std::string& dir) {
  return mount(dir.c_str(), dir.c_str(), nullptr, MS_BIND, nullptr) == 0 &&
         mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) == 0;
}

// an output set whose second target cannot be replaced (its folder turned read-only after the
// staging): the first, already replaced, gets its old content back; 0 if all held
int SecondRenameFails(const std::string& dir) {
  fs::create_directories(dir + "/ro");
  Put(dir + "/a.json", "old a");
  Put(dir + "/ro/b.csv", "old b");
  OutputSet out;
  out.Write(dir + "/a.json", "new a");
  out.Write(dir + "/ro/b.csv", "new b");
  Put(out.Stage(dir + "/c.png"), "png");  // after the failing one: never replaced
  if (!MakeReadOnly(dir + "/ro")) return 77;
  try {
    out.Commit();
    return 1;
  } catch (const IoError& e) {
    if (std::string(e.what()) != dir +
                                     "/ro/b.csv: cannot write (Read-only file system); the "
                                     "outputs replaced before it were restored") {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
  }
  if (Content(dir + "/a.json") != "old a") return 3;
  if (Content(dir + "/ro/b.csv") != "old b") return 4;
  if (fs::exists(dir + "/c.png")) return 5;
  // every temporary file and backup is gone but the one the read-only folder keeps
  if (Listing(dir) != "a.json ro") return 6;
  return 0;
}

TEST(FileIoTest, OutputSetRestoresTheReplacedTargetsWhenALaterOneFails) {
  const std::string dir = Dir("set_rollback");
  int code = InPrivateTmpfs(dir, [&] { return SecondRenameFails(dir); });
  if (code == 77) GTEST_SKIP() << "no private tmpfs and bind mounts here (unshare -rm)";
  EXPECT_EQ(code, 0);
  // the same where the file system cannot exchange two names: from a backup hard link
  code = InPrivateTmpfs(dir, [&] {
    file_io_internal::g_exchange_disabled = true;
    return SecondRenameFails(dir);
  });
  EXPECT_EQ(code, 0);
}

TEST(FileIoTest, Fnv1aMatchesPublishedVectors) {
  // test vectors of the FNV reference (http://www.isthe.com/chongo/tech/comp/fnv/)
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(Fnv1a64("bar", Fnv1a64("foo")), Fnv1a64("foobar"));
  EXPECT_EQ(HexDigest(0xaf63dc4c8601ec8cULL), "af63dc4c8601ec8c");
}

}  // namespace
}  // namespace hrc
