# A long stream: 20,000 pairs in 50 batches of 400 of the 2-link arm's forward kinematics (as the
# output-scale scenarios: joint angles in, positions out, 5 mm noise), over a joint disc about
# (0.3, 1.2) rad whose radius grows from 0.3 to 1.0 rad: many updates on a smooth map. The SGPR refit
# (all data, every batch) is not affordable here and is not run.
name: long_stream
kind: stream
regime: long
num_inducing: 20
comparators: [ssgp]
stream:
  function: arm_fk
  domain: disc
  center: [0.3, 1.2]
  start_extent: 0.3
  end_extent: 1.0
  num_batches: 50
  batch_size: 400
  noise: 0.005
