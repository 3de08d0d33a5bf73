#pragma once
// Options of the synthetic stereo world: the world generator, the photometric model of the
// cameras, and the built-in city route. Parsed strictly from YAML (config/synth.yaml).
#include <cogmap/config/reader.h>

#include <cstdint>

namespace cogmap::synth {

struct WorldOptions {
  std::uint64_t seed = 1;          ///< world seed: object layout and every texture
  double camera_height = 1.65;     ///< m, camera above the road (KITTI camera 0)
  double clearance = 4.0;          ///< m, minimum 2D distance of any object to any route point
  double road_half_width = 6.5;    ///< m, asphalt (lanes + parking) from the route to the kerb
  double sidewalk_width = 3.0;     ///< m, paved strip behind the kerb
  double cell_size = 4.0;          ///< m, uniform 2D grid cell of the ray caster
  double max_distance = 220.0;     ///< m, rays end here (fog hides the cut)
  double fog_start = 90.0;         ///< m, distance where fog begins
  double building_density = 0.8;   ///< 0..1, fraction of built-up zones along the route
  double tree_density = 0.5;       ///< 0..1, probability of a tree per tree slot
  double car_density = 0.5;        ///< 0..1, probability of a parked car per car slot
  double pole_spacing = 28.0;      ///< m, mean distance between poles on each side
  double ground_smoothing = 4.0;   ///< m, std-dev of the ground height smoothing along the route
  bool guard_rails = false;        ///< continuous guard rails at both road edges (highway)
  double far_lateral_scale = 1.0;  ///< scales the lateral distance of far structures in open zones
  /// Dashed lane lines (6 m dash, 6 m gap) every lane_width m from the route; the dash phase
  /// runs along world z, so use it for routes that head roughly along z. 0 = none.
  double lane_width = 0.0;
};
void ReadOptions(config::Reader& r, WorldOptions* o);

struct PhotometricOptions {
  std::uint64_t seed = 1;           ///< sensor noise and exposure seed
  bool noise = true;                ///< additive Gaussian sensor noise, new per frame and camera
  double noise_sigma = 1.5;         ///< grey levels (0..255), std-dev of the sensor noise
  bool vignette = true;             ///< radial fall-off of brightness
  double vignette_strength = 0.25;  ///< relative darkening at the image corners
  bool exposure = true;             ///< slow affine brightness drift I' = gain * I + bias
  double gain_amplitude = 0.08;     ///< relative amplitude of the gain drift
  double bias_amplitude = 6.0;      ///< grey levels, amplitude of the bias drift
  double exposure_period = 300.0;   ///< frames, period of the slowest exposure component
  // Stereo rig imperfections (all off by default): a real rig's two cameras differ in gain and
  // response, are rectified to a fraction of a pixel only, and blur during the exposure.
  double right_gain = 1.0;          ///< right camera gain relative to the left
  double left_gamma = 1.0;          ///< response I' = 255 (I / 255)^gamma of the left camera
  double right_gamma = 1.0;         ///< ... of the right camera
  double right_noise_sigma = -1.0;  ///< grey levels, right camera noise; < 0: noise_sigma
  double right_v_offset = 0.0;      ///< px, vertical rectification error of the right camera
  double right_u_offset = 0.0;      ///< px, horizontal error: every disparity reads this larger
  double motion_blur = 0.0;         ///< shutter time as a fraction of the frame interval
  int blur_samples = 4;             ///< poses averaged over the shutter time
};
void ReadOptions(config::Reader& r, PhotometricOptions* o);

struct CityOptions {
  double block_size = 110.0;      ///< m between parallel streets
  double turn_radius = 11.0;      ///< m, radius of the rounded corners at intersections
  double min_speed = 5.0;         ///< m/s, target speed through turns
  double max_speed = 13.5;        ///< m/s, upper bound of the straight-line cruise speeds
  double accel = 1.2;             ///< m/s^2, acceleration limit
  double decel = 1.8;             ///< m/s^2, braking limit
  double rate = 10.0;             ///< Hz, frame rate
  double hill_height = 3.0;       ///< m, amplitude of the terrain undulation
  double roll_per_accel = 0.006;  ///< rad per m/s^2 of lateral acceleration (body roll)
  std::uint64_t seed = 1;         ///< cruise-speed seed
};
void ReadOptions(config::Reader& r, CityOptions* o);

struct SynthOptions {
  WorldOptions world;
  PhotometricOptions photometric;
  CityOptions city;
  int png_compression = 1;  ///< 0..9; 1 is fast and still ~2x smaller than raw
};
void ReadOptions(config::Reader& r, SynthOptions* o);

}  // namespace cogmap::synth
