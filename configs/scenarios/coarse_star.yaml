# Coarse waypoints: Table I's star (planar 6-link arm, 0.2 m five-pointed star) at three times its
# waypoint spacing (34 waypoints instead of 100), three training passes and a frozen pass.
name: coarse_star
kind: teleop
regime: coarse
num_inducing: 25
teleop:
  robot: {kind: planar, link_lengths: [0.2, 0.2, 0.15, 0.15, 0.15, 0.15]}
  q0: [0.2, 0.5, 0.5, 0.4, 0.4, 0.3]
  trajectory:
    shape: star
    num_points: 34
    center_offset: [-0.2, 0.0]
    params: {radius: 0.2}
  loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
