# Held out (not used to choose any default): the growing sine of the suite carried to 100, about 16
# periods, over 50 batches of 30, M = 10: far more periods than the base model's inducing inputs hold.
name: sine_long
kind: stream
regime: growing
num_inducing: 10
stream: {function: sine, domain: interval, start_extent: 2.5, end_extent: 100.0, num_batches: 50, batch_size: 30, noise: 0.05}
