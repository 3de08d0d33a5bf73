#include <cogmap/synth/options.h>

namespace cogmap::synth {

void ReadOptions(config::Reader& r, WorldOptions* o) {
  r.Get("seed", &o->seed);
  r.Get("camera_height", &o->camera_height, 0.2, 10.0);
  r.Get("clearance", &o->clearance, 0.5, 50.0);
  r.Get("road_half_width", &o->road_half_width, 1.0, 30.0);
  r.Get("sidewalk_width", &o->sidewalk_width, 0.0, 20.0);
  r.Get("cell_size", &o->cell_size, 1.0, 50.0);
  r.Get("max_distance", &o->max_distance, 10.0, 2000.0);
  r.Get("fog_start", &o->fog_start, 0.0, 2000.0);
  r.Get("building_density", &o->building_density, 0.0, 1.0);
  r.Get("tree_density", &o->tree_density, 0.0, 1.0);
  r.Get("car_density", &o->car_density, 0.0, 1.0);
  r.Get("pole_spacing", &o->pole_spacing, 2.0, 1000.0);
  r.Get("ground_smoothing", &o->ground_smoothing, 0.5, 100.0);
  r.Get("guard_rails", &o->guard_rails);
  r.Get("far_lateral_scale", &o->far_lateral_scale, 0.5, 20.0);
  r.Get("lane_width", &o->lane_width, 0.0, 10.0);
  if (o->fog_start >= o->max_distance) r.Fail("fog_start", "must be less than max_distance");
}

void ReadOptions(config::Reader& r, PhotometricOptions* o) {
  r.Get("seed", &o->seed);
  r.Get("noise", &o->noise);
  r.Get("noise_sigma", &o->noise_sigma, 0.0, 50.0);
  r.Get("vignette", &o->vignette);
  r.Get("vignette_strength", &o->vignette_strength, 0.0, 0.9);
  r.Get("exposure", &o->exposure);
  r.Get("gain_amplitude", &o->gain_amplitude, 0.0, 0.5);
  r.Get("bias_amplitude", &o->bias_amplitude, 0.0, 50.0);
  r.Get("exposure_period", &o->exposure_period, 1.0, 1e6);
  r.Get("right_gain", &o->right_gain, 0.5, 2.0);
  r.Get("left_gamma", &o->left_gamma, 0.3, 3.0);
  r.Get("right_gamma", &o->right_gamma, 0.3, 3.0);
  r.Get("right_noise_sigma", &o->right_noise_sigma, -1.0, 50.0);
  r.Get("right_v_offset", &o->right_v_offset, -5.0, 5.0);
  r.Get("right_u_offset", &o->right_u_offset, -5.0, 5.0);
  r.Get("motion_blur", &o->motion_blur, 0.0, 1.0);
  r.Get("blur_samples", &o->blur_samples, 1, 32);
}

void ReadOptions(config::Reader& r, CityOptions* o) {
  r.Get("block_size", &o->block_size, 40.0, 1000.0);
  r.Get("turn_radius", &o->turn_radius, 3.0, 30.0);
  r.Get("min_speed", &o->min_speed, 1.0, 30.0);
  r.Get("max_speed", &o->max_speed, 1.0, 40.0);
  r.Get("accel", &o->accel, 0.1, 10.0);
  r.Get("decel", &o->decel, 0.1, 10.0);
  r.Get("rate", &o->rate, 1.0, 100.0);
  r.Get("hill_height", &o->hill_height, 0.0, 30.0);
  r.Get("roll_per_accel", &o->roll_per_accel, 0.0, 0.1);
  r.Get("seed", &o->seed);
  if (o->min_speed > o->max_speed) r.Fail("min_speed", "must not exceed max_speed");
  if (2 * o->turn_radius >= o->block_size) r.Fail("turn_radius", "must be less than half a block");
}

void ReadOptions(config::Reader& r, SynthOptions* o) {
  config::Reader world = r.Child("world");
  ReadOptions(world, &o->world);
  config::Reader photometric = r.Child("photometric");
  ReadOptions(photometric, &o->photometric);
  config::Reader city = r.Child("city");
  ReadOptions(city, &o->city);
  r.Get("png_compression", &o->png_compression, 0, 9);
}

}  // namespace cogmap::synth
