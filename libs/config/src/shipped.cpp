#include "cogmap/config/shipped.h"

#include <filesystem>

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

}  // namespace cogmap::config
