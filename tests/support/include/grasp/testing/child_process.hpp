#pragma once
// A program run as a child process, the way a user runs it from a shell: argv (no shell),
// stdout and stderr into one log file, and every wait bounded. The destructor kills (SIGKILL)
// and reaps a child that is still running, so a failing test never leaves a process behind.
#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace grasp::testing {

class ChildProcess {
 public:
  // Starts the program at path argv[0] (PATH is not searched) with the arguments; stdin is
  // /dev/null, stdout and stderr go to `log` (truncated first). started() says whether it ran.
  ChildProcess(const std::vector<std::string>& argv, std::filesystem::path log);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }
  // The exit code once the child exits within the timeout (128 + N when killed by signal N);
  // nullopt while it still runs.
  std::optional<int> wait(int timeout_ms);
  void signal(int sig);                   // no-op once the child has been reaped
  [[nodiscard]] pid_t pid() const { return pid_; }  // for /proc/<pid>/... (-1: not started)
  [[nodiscard]] std::string log() const;  // what it wrote so far

 private:
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::filesystem::path log_;
};

struct ProcessResult {
  std::optional<int> exit_code;  // nullopt: still running at the deadline (then killed)
  std::string output;            // stdout and stderr, interleaved as written
};

// Runs argv to its end within the timeout, its output in `log`.
ProcessResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& log, int timeout_ms);

}  // namespace grasp::testing
