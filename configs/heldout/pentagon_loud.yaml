# Held out: the suite's noisy pentagon with three times its noise: 3 mm on every recorded position and
# 1.5 degrees on every joint reading; three training passes, then a frozen pass, error on the true pose.
name: pentagon_loud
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
  loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3, position_noise: 0.003, joint_noise_degrees: 1.5}
