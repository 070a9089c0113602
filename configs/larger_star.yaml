# A larger star for the planar 6-link arm of Table I's star: circumradius 0.3 m instead of 0.2 m.
# Not in the paper: a larger path, where the first pass strays and opens many local models on few
# pairs, the case that separates the mixture rules (docs/choices.md). Otherwise the Table I
# star's settings, SolarGP at its defaults.
name: larger_star
robot: {kind: planar, link_lengths: [0.2, 0.2, 0.15, 0.15, 0.15, 0.15]}
q0: [0.2, 0.5, 0.5, 0.4, 0.4, 0.3]
trajectory:
  shape: star
  num_points: 100
  center_offset: [0.0, -0.3]          # center below the start pose: within 0.75 m of the base (reach 1 m)
  params: {radius: 0.3, rotation: 1.5707963267948966}   # first tip up, at the start pose
model: {kind: solar, params: {num_inducing: 25}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
