# Fig. 7 (bottom): an interpolated square. Baxter's left arm (s0, s1, e1, w1 learned) traces a 0.3 m
# square in the vertical plane across the arm (along (1, -1, 0) and down) from the neutral hand
# position: straight interpolation between its corners, 40 steps a side (161 waypoints per pass).
# Three training passes (an update every 10 steps), then a frozen pass. Sequential loop.
name: fig7_square
robot: {kind: baxter, active_joints: [s0, s1, e1, w1]}
q0: [0.0, -0.55, 0.75, 1.26]
trajectory:
  shape: setpoints
  center_offset: [0.0, 0.0, 0.0]
  params:
    goals:
      - [0.0, 0.0, 0.0]
      - [0.2121, -0.2121, 0.0]
      - [0.2121, -0.2121, -0.3]
      - [0.0, 0.0, -0.3]
      - [0.0, 0.0, 0.0]
    steps_per_goal: 40
    interpolate: true
model: {kind: solar, params: {num_inducing: 25, w_gen: 0.975, max_iters: 50}}
loop: {num_init: 25, init_jitter_degrees: 3.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
