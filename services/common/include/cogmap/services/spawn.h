#pragma once
// The one way cogmap starts programs (cogmap run/launch, the multi-process tests): an argv
// vector handed to posix_spawn (or fork + exec), never a shell string, so no path or argument is
// ever re-parsed (a quote or a space in a path is just a character).
#include <sys/types.h>

#include <string>
#include <vector>

namespace cogmap::services {

// Starts argv[0] (a path) with stdout and stderr into `log` (truncated; empty: inherited).
// Throws std::runtime_error naming the program when it cannot be started. die_with_parent: the
// child gets SIGKILL when the calling thread's process dies (Linux PR_SET_PDEATHSIG; call it from
// a thread that lives as long as the child should, e.g. the main thread).
pid_t Spawn(const std::vector<std::string>& argv, const std::string& log = "",
            bool die_with_parent = false);

// Exit code of a waitpid status; 128 + signal when killed.
int ExitCode(int status);
// "exited with code N" / "was killed by signal N".
std::string DescribeStatus(int status);

// Starts argv and waits for it; returns its exit code (127 when it cannot be started).
int RunProgram(const std::vector<std::string>& argv, const std::string& log = "");

// A started child: polled with Running(), waited for with a timeout, killed when destroyed
// while still running.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::string& log);
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  bool Running();
  // Exit code, or -1 on timeout.
  int Wait(double timeout_s);
  void Signal(int sig);
  pid_t pid() const { return pid_; }
  int status() const { return status_; }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool done_ = false;
};

}  // namespace cogmap::services
