# Table I, spiral: planar 4-link arm (reach 1.0 m), two-turn spiral out to 0.2 m from its center.
name: spiral
robot: {kind: planar, link_lengths: [0.3, 0.3, 0.2, 0.2]}
q0: [0.2, 0.7, 0.7, 0.6]
trajectory:
  shape: spiral
  num_points: 100
  center_offset: [0.0, 0.0]
  params: {radius: 0.2, turns: 2.0}
# SolarGP at its defaults (docs/choices.md) with the paper's M for this case.
model: {kind: solar, params: {num_inducing: 25}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0077, num_models: 4, num_inducing: 25}
