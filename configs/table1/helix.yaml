# Table I, helix: 3-D 3-link arm (base yaw + two pitch links, reach 1.0 m), helix of radius 0.1 m,
# height 0.2 m, two turns, about the vertical axis.
name: helix
robot: {kind: spatial, num_links: 3, reach: 1.0}
q0: [0.3, 0.6, -1.2]
trajectory:
  shape: helix
  num_points: 100
  center_offset: [-0.1, 0.0, 0.1]
  params: {radius: 0.1, height: 0.2, turns: 2.0}
# SolarGP at its defaults (docs/choices.md) with the paper's M for this case.
model: {kind: solar, params: {num_inducing: 30}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0068, num_models: 3, num_inducing: 30}
