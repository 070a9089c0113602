# Held out: the suite's growing sine (2.5 to 32.5 over 20 batches of 30) with M = 5 per model.
name: sine_small_m
kind: stream
regime: growing
num_inducing: 5
stream: {function: sine, domain: interval, start_extent: 2.5, end_extent: 32.5, num_batches: 20, batch_size: 30, noise: 0.05}
