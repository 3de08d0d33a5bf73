#pragma once
// How a recognised place calibrates an attractor network (docs/architecture.md §1: a recognised
// place is a measurement, not an identity). A re-activated view carries the measured pose of the
// current frame in the frame that stored the snapshot; only a verified, near measurement
// calibrates, and the snapshot is moved by it before injection. The gate and the fractional shifts
// live here, shared by the HD and grid networks.
#include <cogmap/config/reader.h>
#include <cogmap/core/planar.h>
#include <cogmap/core/types.h>

#include <cstdint>
#include <optional>
#include <vector>

namespace cogmap::calib {

// How a stored snapshot is injected back into its network when its view recurs.
struct InjectionOptions {
  double strength = 0.1;  ///< c: injected current = c * (network-defined scaling of) snapshot
  int frames = 1;         ///< duration: number of frames the injection lasts after a recurrence
  double max_distance_m = 2.5;  ///< gate: measured horizontal distance to the stored frame, m
  double max_yaw_deg = 30.0;    ///< gate: measured |yaw| between stored and current frame, deg
};
void ReadOptions(config::Reader& r, InjectionOptions* o);

// The planar measurement of `view` when it may calibrate: a valid, verified re-activation
// (novel = false) measured within max_distance_m and max_yaw_deg. Otherwise nullopt.
std::optional<PlanarViewMeasurement> GatedMeasurement(const ViewActivation& view,
                                                      const InjectionOptions& o);

// One accepted recurrence, for the services' log.
struct Calibration {
  std::uint32_t view_id = 0;
  std::uint64_t view_frame = 0;       ///< frame that stored the snapshot (ViewActivation)
  PlanarViewMeasurement measurement;  ///< current frame in the stored frame's planar frame
};

// out(j) = in(j - shift) on a ring, by linear interpolation between the two nearest samples.
// Linear (not Fourier) interpolation keeps the profile non-negative and its sum exact; the
// extra blur (variance f(1 - f) <= 1/4 sample^2) is far below the bumps' widths.
std::vector<float> ShiftRing(const std::vector<float>& in, double shift);

// out(x, y) = in(x - shift_x, y - shift_y) on an n x n torus stored [y][x], bilinearly
// (the two ring shifts applied in turn; non-negative, sum exact).
std::vector<float> ShiftTorus(const std::vector<float>& in, int n, double shift_x, double shift_y);

}  // namespace cogmap::calib
