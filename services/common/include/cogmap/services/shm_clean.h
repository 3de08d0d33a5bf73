#pragma once
// Shared memory that dead DDS processes left behind. Fast DDS keeps its shared-memory transport
// in files under /dev/shm: per participant a segment `fastrtps_<16 hex>` and per port
// `fastrtps_port<N>`, each with a lock file (`..._el`) that its live owner holds with flock(2),
// and per port a semaphore `sem.fastrtps_port<N>_mutex`. A process killed with -9 never removes
// them (measured: 78 files, 169 MB after one pipeline killed at once), and a day of tests filled
// a default container's /dev/shm. What `fastdds shm clean` does, here without Python: a lock
// file that nobody holds belongs to a dead owner, so it and its files go.
#include <cstdint>
#include <string>

namespace cogmap::services {

struct ShmCleanResult {
  int files = 0;            ///< files removed
  std::uint64_t bytes = 0;  ///< their size on disk
};

// Removes the files of every Fast DDS segment and port in `dir` whose lock file is not held.
// Safe while other DDS processes run: their lock files are held, so their files stay.
ShmCleanResult RemoveDeadShm(const std::string& dir = "/dev/shm");

}  // namespace cogmap::services
