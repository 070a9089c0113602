# Held out: the suite's wave disc grown to radius 4 (about 50 square units) over 20 batches of 25,
# M = 8: the base model holds far less of it than in the suite.
name: disc_wide_small_m
kind: stream
regime: growing
num_inducing: 8
stream: {function: waves, domain: disc, start_extent: 0.5, end_extent: 4.0, num_batches: 20, batch_size: 25, noise: 0.05}
