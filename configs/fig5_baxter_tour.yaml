# Fig. 5 by the paper's protocol: Baxter's left arm (simulated) learned from scratch while it is
# teleoperated over a large part of its workspace, a trainer process learning beside prediction
# (solar_gp.teleop.runtime). Only s0, s1, e1, w1 are learned; the other joints stay at the neutral
# pose, where the run starts: 25 initial pairs jittered by +/- 3 degrees, commands at 50 Hz. The paper
# does not give its path; ours is a closed tour from the neutral hand position through four regions
# (low, forward-low, right-high, near-high) and back, straight legs of 150 waypoints (3 s) each: 751
# waypoints (15 s) per pass, 1.59 m long, 0.35 x 0.30 x 0.50 m across, every waypoint reachable by the
# four joints within their limits (tests/test_paper_cases.py checks it). First pass training, two more
# training passes, then a frozen pass. SOLAR-GP with 25 inducing inputs and the w_gen of the authors'
# launch file (0.975), every other setting at the package's defaults but 50 optimiser iterations per
# update (at 200 the trainer lags the hand: docs/experiments.md, "Fig. 5").
name: baxter_tour
robot: {kind: baxter, active_joints: [s0, s1, e1, w1]}
q0: [0.0, -0.55, 0.75, 1.26]
trajectory:
  shape: setpoints
  center_offset: [0.0, 0.0, 0.0]
  params:
    goals:
      - [0.0, 0.0, 0.0]
      - [0.0, 0.0, -0.25]
      - [0.25, -0.15, -0.15]
      - [0.2, -0.25, 0.15]
      - [-0.1, 0.05, 0.25]
      - [0.0, 0.0, 0.0]
    steps_per_goal: 150
    interpolate: true
model: {kind: solar, params: {num_inducing: 25, w_gen: 0.975, max_iters: 50}}
loop:
  num_init: 25
  init_jitter_degrees: 3.0
  train_every: 50   # at least 50 pairs (1 s of commands) an update: smaller batches diverge under lag
                    # (docs/runtime.md, "Stability under lag")
  num_train_passes: 3
  rate_hz: 50.0
seeds: [0, 1, 2]
paper: {rmse: 0.0044}
