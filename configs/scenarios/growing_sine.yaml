# A 1-D input range that grows 13-fold over 20 batches: sin(x) + N(0, 0.05^2), batch 0 on [0, 2.5],
# each later batch on the next 1.58 of the range, up to [0, 32.5] (about five periods). Ten inducing
# inputs hold about one period, so the base model cannot hold the whole range: the local models must.
name: growing_sine
kind: stream
regime: growing
num_inducing: 10
stream:
  function: sine
  domain: interval
  start_extent: 2.5
  end_extent: 32.5
  num_batches: 20
  batch_size: 30
  noise: 0.05
