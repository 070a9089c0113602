# Held out: the suite's growing sine in 60 batches of 10 pairs instead of 20 of 30.
name: sine_small_batches
kind: stream
regime: growing
num_inducing: 10
stream: {function: sine, domain: interval, start_extent: 2.5, end_extent: 32.5, num_batches: 60, batch_size: 10, noise: 0.05}
