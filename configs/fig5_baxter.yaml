# Fig. 5: Baxter's left arm (simulated), learned from scratch while it is teleoperated, with a trainer
# process beside prediction (solar_gp.teleop.runtime). Only s0, s1, e1, w1 are learned; the other joints
# stay at the neutral pose, where the run starts: 25 initial pairs jittered by +/- 3 degrees, commands at
# 50 Hz, 25 inducing inputs, w_gen 0.975 as in the authors' launch file (docs/experiments.md). The paper's
# path is not given: ours is a circle of 0.15 m radius in the vertical plane facing out along the arm
# (normal at 45 degrees in the torso frame), from the neutral hand position, 400 waypoints (8 s) per
# pass. Nearest-model prediction, as measured (the Table I configs use local_precision), 50 iterations
# per update. The authors' joint-space low-pass filter (lowpass_coefficient: 0.2) is left out: on this
# 4-joint arm, which reaches a position in a 1-D family of poses, the filtered command depends on the
# previous pose, so the pairs recorded stop being one function of position and learning diverges
# (docs/experiments.md, "Fig. 5").
name: baxter_circle
robot: {kind: baxter, active_joints: [s0, s1, e1, w1]}
q0: [0.0, -0.55, 0.75, 1.26]
trajectory:
  shape: circle
  num_points: 400
  center_offset: [-0.075, 0.075, 0.1061]   # the path starts at the neutral hand position
  params: {radius: 0.15, normal: [1.0, 1.0, 0.0]}
model: {kind: solar, params: {num_inducing: 25, w_gen: 0.975, weighting: nearest, max_iters: 50}}
loop:
  num_init: 25
  init_jitter_degrees: 3.0
  train_every: 50   # at least 50 pairs (1 s of commands) an update: smaller batches diverge under lag
                    # (docs/runtime.md, "Stability under lag")
  num_train_passes: 3
  rate_hz: 50.0
seeds: [0, 1, 2]
paper: {rmse: 0.0044}
