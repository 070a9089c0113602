# A workspace tour on Table I's 3-D 3-link arm (base yaw, two pitch joints, reach 1 m): four regions
# centered at (0.73, 0.24, 0), (0.30, 0.60, 0.40), (0.50, -0.30, 0.50) and (0.60, 0.20, -0.40) m, above
# and below the base, 0.61-0.83 m from it; a horizontal loop of 6 cm radius at each, joined by straight
# transits at the loops' 2 cm spacing. One training pass, then a frozen pass revisiting all four.
name: tour_spatial
kind: teleop
regime: tour
num_inducing: 25
teleop:
  robot: {kind: spatial, num_links: 3, reach: 1.0}
  q0: [0.3, 0.6, -1.2]
  trajectory:
    shape: tour
    num_points: 20
    center_offset: [-0.06, 0.0, 0.0]
    params:
      radius: 0.06
      offsets: [[0.0, 0.0, 0.0], [-0.4285, 0.3561, 0.4], [-0.2285, -0.5439, 0.5], [-0.1285, -0.0439, -0.4]]
  loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 1}
