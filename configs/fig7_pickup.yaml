# Fig. 7 (middle): a pick-up as a sequence of setpoints with a pause at each. Baxter's left arm (s0, s1,
# e1, w1 learned) from the neutral hand position: over the object, down, up, over the place, down, up,
# back; each leg is 25 straight steps and each goal is held for 25 steps (a goal listed twice is a
# pause). Two training passes (an update every 10 steps), then a frozen pass. Sequential loop.
name: fig7_pickup
robot: {kind: baxter, active_joints: [s0, s1, e1, w1]}
q0: [0.0, -0.55, 0.75, 1.26]
trajectory:
  shape: setpoints
  center_offset: [0.0, 0.0, 0.0]
  params:
    goals:
      - [0.0, 0.0, 0.0]
      - [0.15, -0.1, -0.05]     # over the object
      - [0.15, -0.1, -0.05]
      - [0.15, -0.1, -0.2]      # down to it
      - [0.15, -0.1, -0.2]
      - [0.15, -0.1, -0.05]     # lift
      - [0.15, -0.1, -0.05]
      - [0.0, -0.25, -0.05]     # over the place
      - [0.0, -0.25, -0.05]
      - [0.0, -0.25, -0.2]      # put down
      - [0.0, -0.25, -0.2]
      - [0.0, -0.25, -0.05]     # up
      - [0.0, -0.25, -0.05]
      - [0.0, 0.0, 0.0]         # back
    steps_per_goal: 25
    interpolate: true
model: {kind: solar, params: {num_inducing: 25, w_gen: 0.975, max_iters: 50}}
loop: {num_init: 25, init_jitter_degrees: 3.0, train_every: 10, num_train_passes: 2}
seeds: [0, 1, 2]
