# Held out: the suite's chirp on [1, 10] in 20 batches of 30 with noise 0.2 (a fifth of the amplitude).
name: chirp_noisy
kind: stream
regime: nonstationary
num_inducing: 10
stream: {function: chirp, domain: interval, start_extent: 1.0, end_extent: 10.0, num_batches: 20, batch_size: 30, noise: 0.2}
