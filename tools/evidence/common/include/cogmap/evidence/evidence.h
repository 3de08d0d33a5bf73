#pragma once
// Helpers shared by the evidence tools (tools/evidence/*_main.cpp): where the shared KITTI data
// is, how a tool reports a failure, and how revisit frames group into stretches.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace cogmap::evidence {

// Ground truth and frame times of KITTI sequence 00 in the shared data folder
// (io::SharedDataDir), or empty paths when there is none.
struct KittiPaths {
  std::string poses, times;
};
KittiPaths SharedKitti00();

// Runs `body` and returns its exit code; on an exception prints "<tool>: <what>" to stderr and
// returns 1.
int ReportErrors(const char* tool, const std::function<int()>& body);

// A run of revisit frames in which consecutive ones are at most max_gap frame numbers apart.
struct Stretch {
  std::size_t first = 0, last = 0;  // frame numbers
};
// Stretches of `frames` (ascending frame numbers of the revisit frames).
std::vector<Stretch> RevisitStretches(const std::vector<std::size_t>& frames, std::size_t max_gap);
// Frames within this many frame numbers of each other belong to one stretch.
constexpr std::size_t kStretchGap = 30;

}  // namespace cogmap::evidence
