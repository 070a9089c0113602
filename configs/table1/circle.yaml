# Table I, circle: 3-D 6-link arm (base yaw + five pitch links, reach 1.0 m), horizontal circle of
# radius 0.2 m.
name: circle
robot: {kind: spatial, num_links: 6, reach: 1.0}
q0: [0.3, 0.5, -0.4, -0.4, -0.3, -0.3]
trajectory:
  shape: circle
  num_points: 100
  centre_offset: [-0.2, 0.0, 0.0]
  params: {radius: 0.2}
# w_gen 0.98 opens about as many local models as the paper reports; at 0.8 the base model's long
# lengthscales open none beyond the first on these paths. At 0.98 every centre is about as close to a
# query as any other (w_k within 5 %) and mixing by w_k / V_k blends in models trained elsewhere;
# local_precision measures proximity in units of the generation distance and predicts as well as the
# nearest model alone, without its failures on a larger path. 10 optimiser iterations per
# (warm-started) update gave a frozen pass as good as 50-200 at a quarter of 50's cost (docs/experiments.md,
# "Measured choices").
model: {kind: solar, params: {num_inducing: 40, w_gen: 0.98, weighting: local_precision, max_iters: 10}}
loop: {num_init: 30, init_jitter_degrees: 5.0, train_every: 10, num_train_passes: 3}
seeds: [0, 1, 2]
paper: {rmse: 0.0086, num_models: 4, num_inducing: 40}
