# A non-stationary map: sin(0.2 x^2) on [0, 10], whose local frequency 0.4 x grows tenfold along the
# range (a period of about 16 near x = 1, 1.6 near x = 10), streamed left to right in 30 batches. One
# stationary kernel must take the shortest lengthscale everywhere; local models can each fit their own.
name: nonstationary_chirp
kind: stream
regime: nonstationary
num_inducing: 10
stream:
  function: chirp
  domain: interval
  start_extent: 1.0
  end_extent: 10.0
  num_batches: 30
  batch_size: 20
  noise: 0.05
