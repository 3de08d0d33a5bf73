#pragma once
// Files the tools find beside their own executable: build/bin/<exe> has the source tree two
// levels up, an install's bin/<exe> has ../share/cogmap.
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>

namespace cogmap {

// The folder of the running executable (from /proc/self/exe), if it can be read.
inline std::optional<std::filesystem::path> ExecutableDir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return std::nullopt;
  return exe.parent_path();
}

// The first candidate that exists, canonical; relative candidates are taken from
// ExecutableDir(). "" when none exists or the executable's folder cannot be read.
inline std::string FindBesideExecutable(std::initializer_list<std::filesystem::path> candidates) {
  const auto dir = ExecutableDir();
  if (!dir) return "";
  std::error_code ec;
  for (const std::filesystem::path& c : candidates) {
    const std::filesystem::path p = c.is_absolute() ? c : *dir / c;
    if (std::filesystem::exists(p, ec)) return std::filesystem::canonical(p, ec).string();
  }
  return "";
}

}  // namespace cogmap
