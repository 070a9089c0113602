# A 3-D input ball whose radius grows from 0.5 to 2 over 15 batches (each from the shell the growth
# added), outputs two plane waves of unit frequency + N(0, 0.05^2): the 3-D growing domain.
name: growing_ball
kind: stream
regime: growing
num_inducing: 20
stream:
  function: waves
  domain: ball
  start_extent: 0.5
  end_extent: 2.0
  num_batches: 15
  batch_size: 30
  noise: 0.05
