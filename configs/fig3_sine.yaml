# Fig. 3: sin(x) + N(0, 0.05^2) streamed over a range growing by 2.5 per batch of 30 pairs.
num_batches: 8
batch_size: 30
batch_width: 2.5
noise: 0.05
num_inducing: 10
base_inducing: 30          # the base model only trains (W, seeding); the authors gave it more
w_gen: 0.5
weighting: paper
max_iters: 100
seed: 0
