#pragma once
// Starts and supervises the processes of a graph: one log per process, a clean stop of all when
// one fails, a non-zero exit naming it.
#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cogmap::cli {

struct ProcessSpec {
  std::string name;
  std::vector<std::string> argv;  ///< argv[0] is resolved against the bin folder
  bool ends_run = false;          ///< when it exits 0, the others finish by themselves
  std::string state_part;         ///< its recovery checkpoints' part (empty: stateless)
};

// Built by BuildGraph (graph.h), the one description of the process graph.
struct Graph {
  std::vector<ProcessSpec> processes;
  int max_deaths = 3;             ///< config run.max_deaths
  double stall_timeout_s = 10.0;  ///< config run.stall_timeout
};

struct LaunchOptions {
  std::string bin_dir;
  std::string log_dir;
  double finish_timeout_s = 120.0;  ///< after the run-ending process exits
  std::function<void()> on_tick;    ///< called every ~100 ms while running (progress)
  std::string control_dir;          ///< where `cogmap swap` leaves requests (with SIGUSR1)
  // Crash recovery: a process that dies (a signal, a runtime error, stopped from outside) is
  // restarted with every other from the newest frame all regions have a recovery checkpoint of
  // in state_dir (--resume-frame F, the player --resume-after F); the max_deaths-th death of
  // one process ends the run.
  std::string state_dir;
  int max_deaths = 3;
  std::function<std::uint64_t()> last_frame_done;  ///< progress, for the recovery message
  // Seconds since a process last reported Health; one silent for stall_timeout_s is stalled
  // (stopped, hung): it is killed, which counts as a death. on_restart: all started anew.
  std::function<double(const std::string& name)> silent_for;
  std::function<void()> on_restart;
  double stall_timeout_s = 10.0;
  // An executable that cannot be started is tried again for this long: it may be being
  // replaced (a relink or an upgrade gives "Permission denied" or "Text file busy" meanwhile).
  double start_retry_s = 20.0;
  // `cogmap run --resume`: every process starts from the newest frame all regions have a
  // recovery checkpoint of in state_dir (as after a death), its logs beside the earlier ones.
  bool resume = false;
};

// A request to replace a running region: stop it (it checkpoints), start `extra_args` appended
// to its command line plus --resume.
struct SwapRequest {
  std::string name;
  std::vector<std::string> extra_args;
};
void WriteSwapRequest(const std::string& control_dir, const SwapRequest& r);
// The launcher's answer to a swap request: "" when done, else why not; nullopt until it answers
// (the answer is taken: a second call waits for the next request's).
std::optional<std::string> TakeSwapResult(const std::string& control_dir);

struct LaunchResult {
  int exit_code = 0;
  std::string failed;  ///< name of the process that failed, if any
  std::string message;
  bool outputs_written = false;  ///< the stream ended early but every region finished
  // A run ended by a death or an interrupt: the newest frame every region has a recovery
  // checkpoint of (their states at one frame, for map.pb); nullopt if there is none.
  std::optional<std::uint64_t> map_frame;
};

LaunchResult Launch(const Graph& graph, const LaunchOptions& options);

// Folder of the running executable (build/bin).
std::string SelfDir();

}  // namespace cogmap::cli
