# Fig. 7 (top): setpoint control. Baxter's left arm (s0, s1, e1, w1 learned), learned from scratch:
# after 25 initial pairs jittered by +/- 3 degrees about the neutral pose, one goal 0.17 m from the
# neutral hand position is commanded 60 times; each iteration predicts the joints for the goal, moves
# there, records the pair reached and updates the model (train_every: 1), so the distance to the goal
# against the iteration shows how fast repeated prediction converges. Sequential loop, no frozen pass.
name: fig7_setpoint
robot: {kind: baxter, active_joints: [s0, s1, e1, w1]}
q0: [0.0, -0.55, 0.75, 1.26]
trajectory:
  shape: setpoints
  center_offset: [0.0, 0.0, 0.0]
  params: {goals: [[0.1, -0.1, -0.1]], steps_per_goal: 60}
model: {kind: solar, params: {num_inducing: 25, w_gen: 0.975, max_iters: 50}}
loop: {num_init: 25, init_jitter_degrees: 3.0, train_every: 1, num_train_passes: 1, frozen_pass: false}
seeds: [0, 1, 2]
