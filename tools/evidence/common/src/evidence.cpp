#include "cogmap/evidence/evidence.h"

#include <cogmap/io/kitti.h>

#include <cstdio>
#include <exception>

namespace cogmap::evidence {

KittiPaths SharedKitti00() {
  const auto shared = io::SharedDataDir();
  if (!shared) return {};
  return {*shared + "/kitti/poses/00.txt", *shared + "/kitti/sequences/00/times.txt"};
}

int ReportErrors(const char* tool, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 1;
  }
}

std::vector<Stretch> RevisitStretches(const std::vector<std::size_t>& frames, std::size_t max_gap) {
  std::vector<Stretch> out;
  for (std::size_t f : frames) {
    if (out.empty() || f > out.back().last + max_gap) out.push_back({f, f});
    out.back().last = f;
  }
  return out;
}

}  // namespace cogmap::evidence
