# A workspace tour on Table I's planar 3-link arm (links 0.4, 0.35, 0.25 m): four regions across the
# reach, centered at (0.32, 0.66), (-0.34, 0.49), (0.82, 0.22) and (0.46, -0.39) m (polar angles -40 to
# 125 degrees, 0.6 to 0.85 m from the base), visited in turn: a loop of 6 cm radius at each, joined by
# straight transits at the loops' 2 cm spacing, and back to the first. One training pass, then a
# frozen pass revisiting all four: the model must keep each region while it learns the next.
name: tour_planar
kind: teleop
regime: tour
num_inducing: 25
teleop:
  robot: {kind: planar, link_lengths: [0.4, 0.35, 0.25]}
  q0: [0.3, 0.9, 0.9]
  trajectory:
    shape: tour
    num_points: 20                    # waypoints of each region's loop
    center_offset: [-0.06, 0.0]       # the first loop starts at the start pose's end effector
    params:
      radius: 0.06
      offsets: [[0.0, 0.0], [-0.6667, -0.1692], [0.4983, -0.4402], [0.1373, -1.0462]]
  loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 1}
