// A child process fed through a pipe: a write to a child that has exited fails, without killing
// the process and without changing its signal dispositions (they belong to the app).
#include "../src/render/subprocess.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <string>
#include <vector>

namespace hrc {
namespace {

TEST(SubprocessTest, WritingToAnExitedChildFailsWithoutSigpipe) {
  struct sigaction before {};
  sigaction(SIGPIPE, nullptr, &before);
  ASSERT_EQ(before.sa_handler, SIG_DFL);  // a SIGPIPE would end this test process
  Subprocess child({"true"}, "coreutils");
  const std::vector<char> bytes(1 << 20, 'x');
  bool ok = true;
  for (int i = 0; i < 8 && ok; ++i) ok = child.Write(bytes.data(), bytes.size());
  EXPECT_FALSE(ok);  // the pipe broke: `true` reads nothing and exits
  EXPECT_EQ(child.Finish(), 0);
  struct sigaction after {};
  sigaction(SIGPIPE, nullptr, &after);
  EXPECT_EQ(after.sa_handler, SIG_DFL);
  sigset_t pending;
  sigpending(&pending);
  EXPECT_FALSE(sigismember(&pending, SIGPIPE));
}

}  // namespace
}  // namespace hrc
