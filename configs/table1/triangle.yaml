# Table I, triangle: 3-D 3-link arm (reach 1.0 m), triangle of circumradius 0.2 m in a vertical plane.
# (Fig. 4's caption says "rectangle" for this case: shape: rectangle with width/height also works.)
name: triangle
robot: {kind: spatial, num_links: 3, reach: 1.0}
q0: [0.3, 0.7, -1.6]
trajectory:
  shape: triangle
  num_points: 100
  center_offset: [0.0, 0.0, 0.2]
  params: {radius: 0.2, normal: [0.0, 1.0, 0.0], rotation: 1.5707963267948966}
# SolarGP at its defaults (docs/choices.md) with the paper's M for this case.
model: {kind: solar, params: {num_inducing: 30}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0091, num_models: 3, num_inducing: 30}
