# A long stream: 20,000 pairs in 50 batches of 400, two plane waves over a 2-D disc whose radius grows
# from 1 to 5. The SGPR refit (all data, every batch) is not affordable here and is not run.
name: long_stream
kind: stream
regime: long
num_inducing: 20
comparators: [ssgp]
stream:
  function: waves
  domain: disc
  start_extent: 1.0
  end_extent: 5.0
  num_batches: 50
  batch_size: 400
  noise: 0.05
