# A push-recovery campaign on the bundled robot (docs/sweep.md):
#   zmpwalk sweep examples/sweep.yaml --out out/sweep --workers 2
# 200 walks of 6 steps; each run draws its own robot mass, floor friction, IMU noise
# and one push (impulse, direction, time) from its seed. SI units.
run: walk
options:
  steps: 6
  push_duration: 0.1          # [s]: a 30 N s push is 300 N for 0.1 s
runs: 200
seed: 2026
vary:
  mass_scale: {uniform: [0.9, 1.1]}      # the simulated robot's mass +-10 %; the controller keeps 45.8 kg
  friction: {uniform: [0.5, 1.0]}        # soles on the ground
  imu_noise: {uniform: [0.0, 1.0]}       # [deg] per axis, white, per tick (gyro and accelerometer scaled)
  push_impulse: {uniform: [0.0, 30.0]}   # [N s]
  push_direction: {choice: [x, -x, y, -y]}
  push_time: {uniform: [1.0, 6.5]}       # [s]: from the first step to the closing one
