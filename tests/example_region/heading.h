#pragma once
// The example region's library (tests only): integrates the yaw rate of Odometry into a heading.
// It stands for a new region's library: typed options with a strict reader, a model that
// validates them on construction, a step, and its state as bytes.
#include <cogmap/config/reader.h>
#include <cogmap/core/types.h>

#include <string>

namespace cogmap::example {

struct HeadingOptions {
  double gain = 1.0;     ///< heading += gain * omega * dt
  double initial = 0.0;  ///< heading before the first frame, rad
};
void ReadOptions(config::Reader& r, HeadingOptions* o);

class HeadingIntegrator {
 public:
  // Throws std::invalid_argument when gain is 0 (the reader allows it: a model-level check).
  explicit HeadingIntegrator(const HeadingOptions& options);
  HdState Step(const Odometry& odo);
  std::string SerializeState() const;
  void DeserializeState(const std::string& bytes);

 private:
  HeadingOptions options_;
  double heading_;
};

}  // namespace cogmap::example
