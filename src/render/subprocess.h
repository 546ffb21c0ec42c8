// Runs a helper program (ffmpeg, gnuplot) with a pipe to its standard input. Internal to the
// rendering and plotting libraries.
#ifndef HRC_SRC_RENDER_SUBPROCESS_H_
#define HRC_SRC_RENDER_SUBPROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace hrc {

// A child process started with `argv` (argv[0] looked up in PATH). Its standard input is a
// pipe we write to; its standard output and error go to a temporary log file. Starting one
// sets SIGPIPE to ignored for the whole process (a write to a dead child then fails cleanly).
// Not thread-safe: one thread owns a Subprocess.
class Subprocess {
 public:
  // Starts the program. Throws std::runtime_error if it cannot be started, with
  // `install_hint` in the message when the program is not in PATH.
  Subprocess(const std::vector<std::string>& argv, std::string install_hint);
  ~Subprocess();
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  // Writes `n` bytes to the child's standard input; returns false if the child has gone.
  bool Write(const void* bytes, size_t n);

  // Closes the child's input, waits for it and returns its exit status (or 128 + signal).
  int Finish();

  // Returns the last lines the child printed (for error messages), after Finish().
  std::string LogTail() const;

  // Returns a message for a failed run: the program, its status and its last output.
  std::string FailureMessage(int status) const;

 private:
  std::string program_;
  std::string install_hint_;
  std::string log_path_;
  pid_t pid_ = -1;
  int stdin_fd_ = -1;
};

// Returns whether `program` is found in PATH.
bool ProgramInPath(const std::string& program);

}  // namespace hrc

#endif  // HRC_SRC_RENDER_SUBPROCESS_H_
