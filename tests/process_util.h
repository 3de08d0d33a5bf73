#pragma once
// Helpers for multi-process tests: start programs from build/bin in the background, wait with a
// timeout, read their output.
#include <cogmap/services/spawn.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace cogmap::test {

inline std::string BinDir() {
  const char* b = std::getenv("COGMAP_BIN_DIR");
  return b ? b : "build/bin";
}
inline std::string TestBinDir() { return BinDir() + "/../tests"; }

// Started with the one spawner of cogmap run (an argv vector, no shell).
using Process = services::Child;

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string TempDir(const std::string& name) {
  const std::string d = "/tmp/cogmap_test_" + name + "_" + std::to_string(getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace cogmap::test
