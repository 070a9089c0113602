# Table I, star: planar 6-link arm (reach 1.0 m), five-pointed star of outer radius 0.2 m.
name: star
robot: {kind: planar, link_lengths: [0.2, 0.2, 0.15, 0.15, 0.15, 0.15]}
q0: [0.2, 0.5, 0.5, 0.4, 0.4, 0.3]
trajectory:
  shape: star
  num_points: 100
  center_offset: [-0.2, 0.0]
  params: {radius: 0.2}
# SolarGP at its defaults (docs/choices.md) with the paper's M for this case.
model: {kind: solar, params: {num_inducing: 25}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0084, num_models: 2, num_inducing: 25}
