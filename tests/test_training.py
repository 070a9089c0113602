"""solar_gp.gp.training: the package's training keeps the noise variance above its floor on exact data."""

import GPy
import numpy as np

from solar_gp import OSGPR
from solar_gp.gp.training import NOISE_FLOOR, floor_noise, train


def exact_pairs(n=40, seed=0):
    """Noise-free pairs, as a simulated robot produces: X [n, 2], Y [n, 2]."""
    X = np.random.default_rng(seed).uniform(-1, 1, (n, 2))
    return X, np.hstack([np.sin(X[:, :1] + X[:, 1:]), np.cos(X[:, :1] - X[:, 1:])])


def test_train_keeps_the_noise_at_or_above_the_floor_and_still_fits():
    X, Y = exact_pairs(20)
    model = OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), X.copy())
    train(model, 300)
    assert model.likelihood.variance.item() >= NOISE_FLOOR
    assert np.isfinite(model.log_likelihood())
    Xs, Ys = exact_pairs(20, seed=1)
    assert np.sqrt(np.mean((model.predict(Xs)[0] - Ys) ** 2)) < 1e-2


def test_floor_noise_raises_a_value_below_the_floor():
    likelihood = GPy.likelihoods.Gaussian(variance=1e-12)
    floor_noise(likelihood)
    assert likelihood.variance.item() >= NOISE_FLOOR


def test_train_with_zero_iterations_only_floors():
    X, Y = exact_pairs(10)
    model = OSGPR(X, Y, GPy.kern.RBF(2), X[:5].copy())
    before = model.param_array.copy()
    train(model, 0)
    np.testing.assert_array_equal(model.param_array, before)


def test_train_takes_the_lean_path_for_rbf_and_gpys_otherwise():
    X, Y = exact_pairs(20)
    rbf = OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), X[:6].copy())
    matern = OSGPR(X, Y, GPy.kern.Matern52(2), X[:6].copy())
    for model in (rbf, matern):
        train(model, 10)
        assert model.likelihood.variance.item() >= NOISE_FLOOR
    assert "lean path" in rbf.optimization_runs[-1].opt_name
    assert "lean path" not in matern.optimization_runs[-1].opt_name
