# Held out: the suite's chirp sin(0.2 x^2) carried to 16 (local period down to about 1) over 40 batches
# of 20, M = 10.
name: chirp_long
kind: stream
regime: nonstationary
num_inducing: 10
stream: {function: chirp, domain: interval, start_extent: 1.0, end_extent: 16.0, num_batches: 40, batch_size: 20, noise: 0.05}
