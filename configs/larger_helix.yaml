# A larger helix for the 3-D 3-link arm of Table I's helix: radius 0.2 m and height 0.4 m, twice Table I's.
# Not in the paper: a larger path, where the first pass strays and opens many local models on few
# pairs, the case that separates the mixture rules (docs/choices.md). Otherwise the Table I
# helix's settings, SolarGP at its defaults.
name: larger_helix
robot: {kind: spatial, num_links: 3, reach: 1.0}
q0: [0.3, 0.6, -1.2]
trajectory:
  shape: helix
  num_points: 100
  center_offset: [-0.2, 0.0, 0.2]
  params: {radius: 0.2, height: 0.4, turns: 2.0}
model: {kind: solar, params: {num_inducing: 30}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
