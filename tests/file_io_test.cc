#include "hrc/base/file_io.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace hrc {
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
