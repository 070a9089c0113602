# Output scale x100: the forward kinematics of a planar 2-link arm (links 0.5 m and 0.4 m), joint
# angles in, positions out (outputs that are not angles), with positions multiplied by 100. The joint
# disc about (0.3, 1.2) rad grows in radius from 0.3 to 1.5 rad over 12 batches; noise 5 mm before
# scaling. The same seed gives the same inputs and noise at every scale, so the relative RMSE should
# not depend on the scale (compared with scale_x1).
name: scale_x100
kind: stream
regime: output_scale
num_inducing: 15
stream:
  function: arm_fk
  domain: disc
  center: [0.3, 1.2]
  start_extent: 0.3
  end_extent: 1.5
  num_batches: 12
  batch_size: 25
  noise: 0.005
  output_scale: 100
