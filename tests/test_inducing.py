"""SOLAR-GP's inducing-input policy: initial and next inducing inputs, the generation distance, regions."""

import GPy
import numpy as np

from solar_gp import OSGPR
from solar_gp.gp.training import train
from solar_gp.local.inducing import (
    bound_inducing_inputs,
    generation_radius,
    initial_inducing_inputs,
    next_inducing_inputs,
    region_box,
    within_generation_distance,
)


def test_initial_inducing_inputs_are_distinct_rows_of_the_pairs():
    X = np.arange(10.0)[:, None]
    Z = initial_inducing_inputs(X, 4, np.random.default_rng(0))
    assert Z.shape == (4, 1) and len(set(Z[:, 0])) == 4 and set(Z[:, 0]) <= set(X[:, 0])
    assert initial_inducing_inputs(X[:3], 4, np.random.default_rng(0)).shape == (3, 1)


def test_next_inducing_inputs_grows_then_refreshes_old_rows():
    rng = np.random.default_rng(0)
    Z, X = np.zeros((3, 1)), np.arange(1.0, 11.0)[:, None]
    grown = next_inducing_inputs(Z, X, 6, 0.0, rng)
    assert grown.shape == (6, 1) and np.all(grown[:3] == 0) and set(grown[3:, 0]) <= set(X[:, 0])
    refreshed = next_inducing_inputs(np.zeros((6, 1)), X, 6, 0.5, rng)
    assert refreshed.shape == (6, 1) and np.count_nonzero(refreshed) == 3
    full = next_inducing_inputs(np.zeros((8, 1)), X[:2], 6, 1.0, rng)
    assert full.shape == (8, 1) and np.count_nonzero(full) == 2
    assert Z.sum() == 0


def test_generation_radius_is_where_the_proximity_of_eq_11_reaches_w_gen():
    W, w_gen = np.array([4.0, 0.25]), 0.8
    rho = generation_radius(W, w_gen)
    for j in range(2):
        step = np.zeros(2)
        step[j] = rho[j]
        np.testing.assert_allclose(np.exp(-0.5 * step**2 @ W), w_gen)
    X = np.zeros((1, 2))
    inside, outside = 0.99 * np.diag(rho), 1.01 * np.diag(rho)
    assert within_generation_distance(inside, X, W, w_gen).all()
    assert not within_generation_distance(outside, X, W, w_gen).any()


def test_bounded_inducing_inputs_stay_in_their_box_while_optimised():
    rng = np.random.default_rng(1)
    X = rng.uniform(-3.0, 3.0, (60, 1))
    Y = np.sin(2.0 * X) + 0.05 * rng.standard_normal((60, 1))
    model = OSGPR(X, Y, GPy.kern.RBF(1), X[:8] * 1.5, likelihood=GPy.likelihoods.Gaussian(variance=0.1))
    low, high = region_box(np.array([[-1.0], [1.0]]), np.array([0.5]))
    np.testing.assert_array_equal(np.concatenate([low, high]), [-1.5, 1.5])
    bound_inducing_inputs(model, low, high)
    assert np.all(model.Z.values >= low) and np.all(model.Z.values <= high)
    np.random.seed(0)
    assert model.checkgrad()
    train(model, 50)
    assert np.all(model.Z.values >= low) and np.all(model.Z.values <= high)
