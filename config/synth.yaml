# cogmap-synth: the synthetic stereo street world (libs/synth). Every option is listed with its
# default. The paper renders no images; all of this is ours, chosen for what the regions need.
world:
  seed: 1                 # world layout and textures; --seed overrides (world and noise)
  camera_height: 1.65     # m, KITTI camera 0 above the road (KITTI setup: 1.65 m)
  clearance: 4.0          # m, no object closer than this to any route point (brief: >= 4 m lateral)
  road_half_width: 6.5    # m, two lanes + parking strip; parked cars sit at 4.1-5.5 m lateral
  sidewalk_width: 3.0     # m, paved strip behind the kerb; buildings start behind it
  cell_size: 4.0          # m, ray-caster grid: ~1-3 shapes per cell in built-up streets
  max_distance: 220.0     # m, ray length; beyond ~200 m the KITTI stereo disparity is < 2 px
  fog_start: 90.0         # m, fog hides the end of the world smoothly (no popping at 220 m)
  building_density: 0.8   # fraction of built-up zones; the rest are open stretches (walls, trees)
  tree_density: 0.5       # probability per tree slot (every 7-15 m per side)
  car_density: 0.5        # probability per parked-car slot in built-up zones
  pole_spacing: 28.0      # m, mean distance between poles per side (thin parallax cues)
  ground_smoothing: 4.0   # m, sigma of the height smoothing; 8 m biased the road by 6 cm in turns
                          # (World.GroundIsCameraHeightBelowTheRoute holds it within 5 cm)
  guard_rails: false      # W-beam guard rails on posts at both road edges (--highway)
  far_lateral_scale: 1.0  # x lateral distance of the far structures of open zones (--highway 2.5)
  lane_width: 0.0         # m, dashed lane lines this far apart (dash phase along world z); 0 none
photometric:
  seed: 1                 # sensor noise and exposure phases
  noise: true             # --no-noise
  noise_sigma: 1.5        # grey levels; mild, of the order of a KITTI Point Grey sensor in daylight
  vignette: true          # --no-vignette
  vignette_strength: 0.25 # 25 % darker in the corners (mild)
  exposure: true          # --no-exposure; affine I' = gain I + bias, same for both cameras
  gain_amplitude: 0.08    # +-8 % gain drift: mild, what a photometric VO must absorb
  bias_amplitude: 6.0     # +-6 grey levels
  exposure_period: 300.0  # frames (30 s at 10 Hz) of the slowest drift component
  # A real rig's imperfections, off by default (--camera-effects sets 1.06, 0.93, 2.0, 0.3, 0.3)
  right_gain: 1.0         # right camera gain relative to the left
  left_gamma: 1.0         # response 255 (I / 255)^gamma of the left camera
  right_gamma: 1.0        # ... of the right camera
  right_noise_sigma: -1.0 # grey levels, right camera noise; < 0: noise_sigma
  right_v_offset: 0.0     # px, vertical rectification error of the right camera
  right_u_offset: 0.0     # px, horizontal rectification error of the right camera (disparity bias)
  motion_blur: 0.0        # shutter time / frame interval; poses interpolated towards the previous frame
  blur_samples: 4         # poses averaged over the shutter time
city:                     # the built-in route (cogmap-synth --route city)
  block_size: 110.0       # m between parallel streets: 29 block edges, 3.1 km, 3551 frames (355 s)
  turn_radius: 11.0       # m, rounded corners at intersections
  min_speed: 5.0          # m/s in turns (lateral acceleration 2.3 m/s^2)
  max_speed: 13.5         # m/s, cruise speeds on straights are drawn from [8, max_speed]
  accel: 1.2              # m/s^2
  decel: 1.8              # m/s^2
  rate: 10.0              # Hz, as KITTI
  hill_height: 3.0        # m, gentle terrain undulation (pitch changes of ~1 deg)
  roll_per_accel: 0.006   # rad per m/s^2 of lateral acceleration: ~0.8 deg body roll in turns
  seed: 1                 # cruise speeds
png_compression: 1        # zlib level 1: PNG encoding is ~10 % of the frame cost (bench_synth)
