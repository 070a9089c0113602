# Held out: the suite's arm map (planar 2-link forward kinematics, joint disc about (0.3, 1.2) rad of
# radius 0.3 to 1.5 over 12 batches of 25) with 2 cm of noise instead of 5 mm, M = 10.
name: arm_map_noisy
kind: stream
regime: growing
num_inducing: 10
stream: {function: arm_fk, domain: disc, center: [0.3, 1.2], start_extent: 0.3, end_extent: 1.5, num_batches: 12, batch_size: 25, noise: 0.02}
