#pragma once
#include <string>
#include <vector>

namespace cogmap::cli {

struct RunArgs {
  std::string dataset;
  std::string out;
  long frames = -1;
  long start = 0;
  std::string config;
  bool realtime = false;
  double rate = 1.0;
  std::string odometry = "vo";  ///< vo | oracle
  double oracle_v_noise = 0.0;
  double oracle_omega_noise = 0.0;
  std::string load_map;
  bool localise = false;  ///< with --load-map: learning off, no new templates
  std::string dg_impl = "learned";
  int domain = 0;
  double timeout_s = 60.0;
  int window = 0;  ///< lockstep frames in flight; 0: the player's default
  bool no_report = false;
  // --resume: continue the run in `out` from the newest checkpoint of every region, nothing
  // removed first.
  bool resume = false;
  std::vector<std::string> command_line;  ///< the options after `run`, kept for --resume
};

// Where a run keeps its options for --resume (in OUT/state, with the checkpoints).
inline constexpr char kRunArgsFile[] = "run_args.txt";

int Run(const RunArgs& args);

}  // namespace cogmap::cli
