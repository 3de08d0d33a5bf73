# Oracle odometry (cogmap run --odometry oracle): Odometry from poses.txt instead of images.
v_noise: 0.0       # m/s std-dev of Gaussian noise added to the speed
omega_noise: 0.0   # rad/s std-dev added to the yaw rate
seed: 1            # noise seed (runs are reproducible)
