#pragma once
// Process-wide heap setting for the per-frame pipelines (a region process, cogmap-vo-run).
#include <malloc.h>

#include <cstdlib>

namespace cogmap::core {

// Serves large blocks (an image pyramid is ~6 MB at 1241x376, a decoded PNG 0.5 MB) from the
// heap and keeps freed memory there. glibc maps blocks above its mmap threshold straight from
// the kernel and unmaps them on free, so until its dynamic threshold has grown past the biggest
// block, every frame touches fresh pages and page-faults them in: measured on the held-out
// synthetic 06 (1241x376, 1101 frames, cogmap-vo-run) the first ~50 frames took twice as long,
// and the VO's p99 per frame was 42.8 ms with glibc's defaults and 25.2 ms with these two values
// (set through GLIBC_TUNABLES; mean 13.05 -> 12.55 ms, the same poses). Whole synthetic 00 run
// (cogmap run, 4541 frames): 29.1 -> 41.0 frames/s, system time 64.6 -> 31.3 s. The cost is that
// freed memory up to `kTrimBytes` stays with the process: 17 s into a synthetic 00 run the
// regions' resident memory summed to 882 MB against 696 MB with glibc's defaults, most of it the
// dentate gyrus keeping its 30 MB checkpoint buffers (218 vs 72 MB). COGMAP_MALLOC_DEFAULTS=1
// leaves glibc's defaults (to measure what this buys, or where memory is tight).
inline void KeepLargeBlocksInHeap() {
  if (const char* env = std::getenv("COGMAP_MALLOC_DEFAULTS"); env && env[0] == '1') return;
  constexpr int kMmapThresholdBytes = 64 << 20;
  constexpr int kTrimBytes = 512 << 20;
  mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes);
  mallopt(M_TRIM_THRESHOLD, kTrimBytes);
}

}  // namespace cogmap::core
