# A 2-D input disc whose radius grows from 0.5 to 4 over 18 batches, each batch drawn from the ring the
# growth added; outputs are two plane waves of unit frequency, sin(a.x) and cos(b.x), + N(0, 0.05^2).
# 15 inducing inputs per model cover a few square units: far less than the final disc (about 50).
name: growing_disc
kind: stream
regime: growing
num_inducing: 15
stream:
  function: waves
  domain: disc
  start_extent: 0.5
  end_extent: 4.0
  num_batches: 18
  batch_size: 25
  noise: 0.05
