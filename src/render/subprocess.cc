#include "subprocess.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace hrc {

bool ProgramInPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    std::string candidate = (dir.empty() ? "." : dir) + "/" + program;
    if (access(candidate.c_str(), X_OK) == 0) return true;
  }
  return false;
}

Subprocess::Subprocess(const std::vector<std::string>& argv, std::string install_hint)
    : program_(argv.at(0)), install_hint_(std::move(install_hint)) {
  char log_template[] = "/tmp/hrc_subprocess_XXXXXX";
  int log_fd = mkstemp(log_template);
  if (log_fd < 0) throw std::runtime_error("cannot create a log file in /tmp");
  close(log_fd);
  log_path_ = log_template;

  // close-on-exec: other children (e.g. gnuplot while a video is open) must not inherit the
  // write end, or this child would never see the end of its input
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("cannot create a pipe for " + program_);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path_.c_str(), O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int rc = posix_spawnp(&pid_, program_.c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[0]);
  if (rc != 0) {
    close(fds[1]);
    pid_ = -1;
    if (rc == ENOENT) {
      throw std::runtime_error(program_ + " not found in PATH (" + install_hint_ + ")");
    }
    throw std::runtime_error("cannot start " + program_ + ": " + std::strerror(rc));
  }
  stdin_fd_ = fds[1];
}

Subprocess::~Subprocess() {
  if (pid_ > 0) Finish();
  if (!log_path_.empty()) unlink(log_path_.c_str());
}

bool Subprocess::Write(const void* bytes, size_t n) {
  // a write to a child that has exited must fail with EPIPE, not kill the process: SIGPIPE is
  // blocked in this thread around the write and the one it raised is taken before unblocking
  // (the process's signal dispositions belong to the app, not to this library)
  sigset_t pipe_signal, before;
  sigemptyset(&pipe_signal);
  sigaddset(&pipe_signal, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_signal, &before);
  const char* p = static_cast<const char*>(bytes);
  bool broken = false;
  while (n > 0 && stdin_fd_ >= 0) {
    ssize_t k = write(stdin_fd_, p, n);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      broken = k < 0 && errno == EPIPE;
      break;
    }
    p += k;
    n -= static_cast<size_t>(k);
  }
  if (broken) {
    const timespec now{0, 0};
    while (sigtimedwait(&pipe_signal, nullptr, &now) < 0 && errno == EINTR) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  return n == 0;
}

int Subprocess::Finish() {
  if (stdin_fd_ >= 0) close(stdin_fd_);
  stdin_fd_ = -1;
  if (pid_ <= 0) return -1;
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::string Subprocess::LogTail() const {
  std::ifstream in(log_path_);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) lines.push_back(line);
  }
  std::string tail;
  for (size_t i = lines.size() > 3 ? lines.size() - 3 : 0; i < lines.size(); ++i) {
    tail += (tail.empty() ? "" : " | ") + lines[i];
  }
  return tail;
}

std::string Subprocess::FailureMessage(int status) const {
  if (status == 127) return program_ + " not found in PATH (" + install_hint_ + ")";
  std::string tail = LogTail();
  return program_ + " failed (exit status " + std::to_string(status) + ")" +
         (tail.empty() ? "" : ": " + tail);
}

}  // namespace hrc
