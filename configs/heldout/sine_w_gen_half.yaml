# Held out: a sine whose range grows 13-fold (2.5 to 32.5) over 40 batches of 30, M = 10, with
# SolarGP(w_gen=0.5): the kind of growing range a user reported on.
name: sine_w_gen_half
kind: stream
regime: growing
num_inducing: 10
solar: {w_gen: 0.5}
stream: {function: sine, domain: interval, start_extent: 2.5, end_extent: 32.5, num_batches: 40, batch_size: 30, noise: 0.05}
