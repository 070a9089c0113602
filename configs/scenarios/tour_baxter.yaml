# A workspace tour on Baxter's left arm (s0, s1, e1, w1 learned; the other joints at the neutral pose):
# four regions centered at (0.60, 0.86, 0.26), (0.85, 0.45, 0.05), (0.35, 0.95, -0.15) and
# (0.45, 0.60, 0.50) m in the torso frame, from below to above the shoulder; a loop of 6 cm radius at
# each in the vertical plane facing out along the arm, joined by straight transits at the loops'
# 2 cm spacing. One training pass (sequential loop), then a frozen pass revisiting all four.
name: tour_baxter
kind: teleop
regime: tour
num_inducing: 25
teleop:
  robot: {kind: baxter, active_joints: [s0, s1, e1, w1]}
  q0: [0.0, -0.55, 0.75, 1.26]
  trajectory:
    shape: tour
    num_points: 20
    center_offset: [-0.03, 0.03, 0.0424264]   # the first loop starts at the neutral hand position
    params:
      radius: 0.06
      normal: [1.0, 1.0, 0.0]
      offsets: [[0.0, 0.0, 0.0], [0.2461, -0.4089, -0.2117], [-0.2539, 0.0911, -0.4117], [-0.1539, -0.2589, 0.2383]]
  loop: {num_init: 25, init_jitter_degrees: 3.0, train_every: 10, num_train_passes: 1}
