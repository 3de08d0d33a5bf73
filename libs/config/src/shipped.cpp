#include "cogmap/config/shipped.h"

#include <cogmap/core/installed_file.h>

#include <cstdio>
#include <stdexcept>

namespace cogmap::config {

std::string ShippedSystemConfig() {
  return FindBesideExecutable({"../../config/default.yaml", "../share/cogmap/default.yaml"});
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
