# Held out: the suite's planar tour with two training passes before the frozen pass.
name: tour_two_passes
kind: teleop
regime: tour
num_inducing: 25
teleop:
  robot: {kind: planar, link_lengths: [0.4, 0.35, 0.25]}
  q0: [0.3, 0.9, 0.9]
  trajectory:
    shape: tour
    num_points: 20
    center_offset: [-0.06, 0.0]
    params:
      radius: 0.06
      offsets: [[0.0, 0.0], [-0.6667, -0.1692], [0.4983, -0.4402], [0.1373, -1.0462]]
  loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 2}
