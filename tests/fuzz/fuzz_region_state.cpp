// libFuzzer: one region's part of a checkpoint or map.pb (hd, grid, dg, expmap, localview, bvc),
// handed to the region's DeserializeState as `cogmap run --resume`, `cogmap swap` and
// --load-map do. The first byte picks the region; the rest is the part. Refusing the bytes (a
// std::exception naming what is wrong) is fine; crashing is not. A state that one model accepts
// must serialise into bytes that a second, fresh model accepts too (else the next checkpoint of
// a resumed run could not be read).
#include <cstdint>
#include <exception>
#include <string>

#include "region_models.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static std::vector<cogmap::fuzz::RegionModel> models = cogmap::fuzz::MakeRegionModels();
  static std::vector<cogmap::fuzz::RegionModel> fresh = cogmap::fuzz::MakeRegionModels();
  if (size == 0) return 0;
  const std::size_t which = data[0] % models.size();
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::string again;
  try {
    models[which].deserialize(bytes);
    again = models[which].serialize();
  } catch (const std::exception&) {
    return 0;
  }
  try {
    fresh[which].deserialize(again);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: an accepted state does not load again: %s\n",
                 models[which].part.c_str(), e.what());
    __builtin_trap();
  }
  return 0;
}
