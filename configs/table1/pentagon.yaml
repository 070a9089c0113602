# Table I, pentagon: planar 3-link arm (reach 1.0 m), pentagon of circumradius 0.2 m.
# The paper gives no link lengths or path sizes; these are ours (see README).
name: pentagon
robot: {kind: planar, link_lengths: [0.4, 0.35, 0.25]}
q0: [0.3, 0.9, 0.9]
trajectory:
  shape: pentagon
  num_points: 100
  center_offset: [-0.2, 0.0]          # the path starts at the start pose's end effector
  params: {radius: 0.2}
# SolarGP at its defaults (docs/choices.md) with the paper's M for this case.
model: {kind: solar, params: {num_inducing: 25}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0045, num_models: 5, num_inducing: 25}
