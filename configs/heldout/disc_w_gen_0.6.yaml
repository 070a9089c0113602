# Held out: the suite's wave disc in 18 batches of 25, M = 15, with SolarGP(w_gen=0.6).
name: disc_w_gen_0.6
kind: stream
regime: growing
num_inducing: 15
solar: {w_gen: 0.6}
stream: {function: waves, domain: disc, start_extent: 0.5, end_extent: 3.0, num_batches: 18, batch_size: 25, noise: 0.05}
