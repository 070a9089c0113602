# Sensor noise on Table I's pentagon (planar 3-link arm, 0.2 m pentagon, 100 waypoints, three
# training passes and a frozen pass): every recorded pair carries 1 mm of Gaussian noise on the
# position and 0.5 degrees on each joint reading. The tracking error is measured on the true pose.
name: noise_pentagon
kind: teleop
regime: noise
num_inducing: 25
teleop:
  robot: {kind: planar, link_lengths: [0.4, 0.35, 0.25]}
  q0: [0.3, 0.9, 0.9]
  trajectory:
    shape: pentagon
    num_points: 100
    center_offset: [-0.2, 0.0]
    params: {radius: 0.2}
  loop:
    num_init: 30
    init_jitter_degrees: 5.0
    train_every: 10
    num_train_passes: 3
    position_noise: 0.001
    joint_noise_degrees: 0.5
