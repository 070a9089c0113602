# Held out: the suite's wave disc (radius 0.5 to 3) in 15 batches of 50, M = 30: a base model that can
# nearly hold the whole disc.
name: disc_large_m
kind: stream
regime: growing
num_inducing: 30
stream: {function: waves, domain: disc, start_extent: 0.5, end_extent: 3.0, num_batches: 15, batch_size: 50, noise: 0.05}
