#include "cogmap/services/spawn.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace cogmap::services {

namespace {

// fork + exec with PR_SET_PDEATHSIG: the child is killed when this thread's process dies (a
// launcher killed with -9 leaves no orphans that keep its DDS domain and files busy). Between
// fork and exec only async-signal-safe calls; exec's errno comes back through a CLOEXEC pipe.
pid_t ForkExecDyingWithParent(char* const* args, const std::string& log) {
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("cannot execute ") + args[0] + ": " +
                             std::strerror(errno));
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipe_fds[0]);
    int err = 0;
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) err = ESRCH;
    if (!err && !log.empty()) {
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0 || dup2(fd, STDOUT_FILENO) < 0 || dup2(fd, STDERR_FILENO) < 0) err = errno;
      if (fd > STDERR_FILENO) close(fd);
    }
    if (!err) {
      execv(args[0], args);
      err = errno;
    }
    if (write(pipe_fds[1], &err, sizeof err) < 0) _exit(127);
    _exit(127);
  }
  close(pipe_fds[1]);
  int err = pid < 0 ? errno : 0;
  if (pid > 0) {
    ssize_t n;
    while ((n = read(pipe_fds[0], &err, sizeof err)) < 0 && errno == EINTR) {
    }
    if (n <= 0) err = 0;  // closed by a successful exec
    if (err != 0) waitpid(pid, nullptr, 0);
  }
  close(pipe_fds[0]);
  if (err != 0) {
    throw std::runtime_error(std::string("cannot execute ") + args[0] + ": " + std::strerror(err));
  }
  return pid;
}

}  // namespace

pid_t Spawn(const std::vector<std::string>& argv, const std::string& log, bool die_with_parent) {
  if (argv.empty()) throw std::runtime_error("Spawn: empty command line");
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  if (die_with_parent) return ForkExecDyingWithParent(args.data(), log);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  pid_t pid = -1;
  const int err = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) {
    throw std::runtime_error("cannot execute " + argv[0] + ": " + std::strerror(err));
  }
  return pid;
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
  return "stopped";
}

int RunProgram(const std::vector<std::string>& argv, const std::string& log) {
  pid_t pid;
  try {
    pid = Spawn(argv, log);
  } catch (const std::runtime_error&) {
    return 127;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 1;
  }
  return ExitCode(status);
}

Child::Child(const std::vector<std::string>& argv, const std::string& log)
    : pid_(Spawn(argv, log)) {}

Child::~Child() {
  if (Running()) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
}

bool Child::Running() {
  if (done_) return false;
  if (waitpid(pid_, &status_, WNOHANG) == pid_) done_ = true;
  return !done_;
}

int Child::Wait(double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  while (Running()) {
    if (std::chrono::steady_clock::now() > deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return ExitCode(status_);
}

void Child::Signal(int sig) {
  if (!done_) kill(pid_, sig);
}

}  // namespace cogmap::services
