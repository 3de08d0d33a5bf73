#pragma once
// The `run` section of the system config: what `cogmap run` itself does around the regions
// (crash recovery, docs/architecture.md).
#include <cogmap/config/reader.h>

namespace cogmap::services {

struct RunOptions {
  int checkpoint_every = 50;    ///< frames between the regions' recovery checkpoints (0: none)
  int max_deaths = 3;           ///< a process that dies this often ends the run
  double stall_timeout = 10.0;  ///< s without Health from a live process: killed (a death)
};
void ReadOptions(config::Reader& r, RunOptions* o);

}  // namespace cogmap::services
