#include "cogmap/config/shipped.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace cogmap::config {

std::string ShippedSystemConfig() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  if (ec) return "";
  for (const fs::path& p :
       {dir / "../../config/default.yaml", dir / "../share/cogmap/default.yaml"}) {
    if (fs::exists(p, ec)) return fs::canonical(p, ec).string();
  }
  return "";
}

std::string ShippedSystemConfigFor(const std::string& tool, const std::string& section) {
  const std::string path = ShippedSystemConfig();
  if (path.empty()) {
    throw std::runtime_error(
        "no --config given and no shipped config/default.yaml beside the binary: name one with "
        "--config");
  }
  std::fprintf(stderr, "%s: %s options from the %s section of %s\n", tool.c_str(), section.c_str(),
               section.c_str(), path.c_str());
  return path;
}

}  // namespace cogmap::config
