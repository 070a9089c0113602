# A larger pentagon for the planar 3-link arm of Table I's pentagon: circumradius 0.3 m instead of 0.2 m.
# Not in the paper: a larger path, where the first pass strays and opens many local models on few
# pairs, the case that separates the mixture rules (docs/choices.md). Otherwise the Table I
# pentagon's settings, SolarGP at its defaults.
name: larger_pentagon
robot: {kind: planar, link_lengths: [0.4, 0.35, 0.25]}
q0: [0.3, 0.9, 0.9]
trajectory:
  shape: pentagon
  num_points: 100
  center_offset: [-0.2897777478867205, -0.07764571353075621]   # 0.34-0.89 m from the base (reach 1 m), away from its singularities
  params: {radius: 0.3, rotation: 0.2617993877991494}   # first vertex at 15 degrees: the start pose
model: {kind: solar, params: {num_inducing: 25}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
