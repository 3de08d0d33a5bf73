#include "cogmap/services/run_options.h"

namespace cogmap::services {

void ReadOptions(config::Reader& r, RunOptions* o) {
  r.Get("checkpoint_every", &o->checkpoint_every, 0, 1000000);
  // Regions of a lockstep run are up to a window (at most 8 frames) apart and keep their two
  // newest checkpoints: closer checkpoints could leave no frame that all of them still have.
  if (o->checkpoint_every > 0 && o->checkpoint_every < 10) {
    r.Fail("checkpoint_every", "0 (no recovery) or at least 10 frames");
  }
  r.Get("max_deaths", &o->max_deaths, 1, 100);
  r.Get("stall_timeout", &o->stall_timeout, 3.0, 3600.0);
}

}  // namespace cogmap::services
