#pragma once
// A one-line progress bar on stderr (only when stderr is a terminal, or when forced).
#include <chrono>
#include <cstdint>
#include <string>

namespace cogmap::services {

class ProgressBar {
 public:
  ProgressBar(std::string label, std::uint64_t total, bool force = false);
  void Update(std::uint64_t done, const std::string& extra = "");
  void Finish(const std::string& extra = "");

 private:
  std::string label_;
  std::uint64_t total_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace cogmap::services
