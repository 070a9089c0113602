"""solar_gp.gp.leave_one_out: the cavity prediction equals the model refitted without the pair."""

import GPy
import numpy as np
import pytest

from solar_gp import OSGPR
from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.gp.leave_one_out import leave_one_out_predictive, leave_one_out_squared_error

KERNELS = {
    "rbf": lambda: GPy.kern.RBF(2, variance=1.3, lengthscale=[0.8, 1.4], ARD=True),
    "matern52": lambda: GPy.kern.Matern52(2, variance=0.9, lengthscale=1.1),
}


def pairs(rng, num):
    X = rng.uniform(-2, 2, size=(num, 2))
    Y = np.column_stack([np.sin(X[:, 0]) * np.cos(X[:, 1]), 0.5 * X[:, 1]])
    return X, Y + 0.1 * rng.normal(size=Y.shape)


def model_of(X, Y, Z, kernel):
    return OSGPR(X, Y, KERNELS[kernel](), Z, likelihood=GPy.likelihoods.Gaussian(variance=0.02))


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_the_leave_one_out_prediction_is_the_model_without_the_pair(kernel):
    """With the inducing inputs and hyperparameters held, removing a pair's factor from q(u) gives the
    prediction of the model of the other pairs: mean and predictive variance, noise included."""
    rng = np.random.default_rng(0)
    X, Y = pairs(rng, 25)
    Z = rng.uniform(-2, 2, size=(8, 2))
    model = LazyOSGPR(model_of(X, Y, Z, kernel))
    mean, var = leave_one_out_predictive(model, X, Y)
    assert mean.shape == (25, 2) and var.shape == (25,)
    for i in (0, 7, 24):
        others = np.arange(25) != i
        expected_mean, expected_var = model_of(X[others], Y[others], Z, kernel).predict(X[i : i + 1])
        np.testing.assert_allclose(mean[i], expected_mean[0], rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(var[i], expected_var[0, 0], rtol=1e-7)
    own_mean, _ = model.predict(X)
    assert np.all(np.mean((Y - mean) ** 2, axis=1) >= np.mean((Y - own_mean) ** 2, axis=1) - 1e-12)
    np.testing.assert_allclose(leave_one_out_squared_error(model, X, Y), np.mean((Y - mean) ** 2, axis=1))


def test_a_pair_outside_every_inducing_input_keeps_the_model_prediction():
    """Where ``k(Z, x) = 0`` the pair moved nothing in q(u): its prediction is the model's own."""
    rng = np.random.default_rng(1)
    X, Y = pairs(rng, 12)
    X[-1] = [60.0, -60.0]
    model = LazyOSGPR(model_of(X, Y, X[:5].copy(), "rbf"))
    mean, var = leave_one_out_predictive(model, X, Y)
    own_mean, own_var = model.predict(X[-1:])
    np.testing.assert_allclose(mean[-1], own_mean[0], atol=1e-12)
    np.testing.assert_allclose(var[-1], own_var[0, 0], rtol=1e-12)
