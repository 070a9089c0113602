# Table I, circle: 3-D 6-link arm (base yaw + five pitch links, reach 1.0 m), horizontal circle of
# radius 0.2 m.
name: circle
robot: {kind: spatial, num_links: 6, reach: 1.0}
q0: [0.3, 0.5, -0.4, -0.4, -0.3, -0.3]
trajectory:
  shape: circle
  num_points: 100
  center_offset: [-0.2, 0.0, 0.0]
  params: {radius: 0.2}
# SolarGP at its defaults (docs/choices.md) with the paper's M for this case.
model: {kind: solar, params: {num_inducing: 40}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0086, num_models: 4, num_inducing: 40}
