#include "cogmap/services/shm_clean.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <system_error>
#include <vector>

namespace cogmap::services {

namespace {

namespace fs = std::filesystem;

// Whether some live process holds the flock(2) of `path` (Fast DDS's RobustExclusiveLock).
bool Held(const fs::path& path) {
  const int fd = open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return true;  // cannot tell: keep it
  const bool held = flock(fd, LOCK_EX | LOCK_NB) != 0;
  close(fd);  // also releases the lock just taken
  return held;
}

void Remove(const fs::path& path, ShmCleanResult* r) {
  struct stat st {};
  if (lstat(path.c_str(), &st) != 0) return;
  std::error_code ec;
  if (!fs::remove(path, ec)) return;
  ++r->files;
  r->bytes += static_cast<std::uint64_t>(st.st_blocks) * 512;
}

}  // namespace

ShmCleanResult RemoveDeadShm(const std::string& dir) {
  static const std::regex kSegmentLock("fastrtps_[0-9a-f]{16}_el");
  static const std::regex kPortLock("fastrtps_port[0-9]{1,5}_el");
  ShmCleanResult r;
  std::error_code ec;
  std::vector<fs::path> dead_segments, dead_ports;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const bool segment = std::regex_match(name, kSegmentLock);
    if (!segment && !std::regex_match(name, kPortLock)) continue;
    if (Held(e.path())) continue;
    (segment ? dead_segments : dead_ports).push_back(e.path());
  }
  for (const auto& lock : dead_segments) {
    const std::string base = lock.string().substr(0, lock.string().size() - 3);
    Remove(base, &r);
    Remove(lock, &r);
  }
  for (const auto& lock : dead_ports) {
    const std::string base = lock.string().substr(0, lock.string().size() - 3);
    Remove(base, &r);
    Remove(lock, &r);
    Remove(fs::path(dir) / ("sem." + fs::path(base).filename().string() + "_mutex"), &r);
  }
  return r;
}

}  // namespace cogmap::services
