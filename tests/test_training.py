"""solar_gp.gp.training: the package's training keeps the noise variance above its floor on exact data."""

import logging

import GPy
import numpy as np
import pytest

from solar_gp import OSGPR, SolarGP
from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.gp.training import NOISE_CEILING, NOISE_FLOOR, floor_noise, train, warn_if_noise_at_ceiling

CEILING_LOGGER = "solar_gp.gp.training"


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


def huge_noise_pairs(scale, n=30, seed=0):
    """Pairs whose outputs are pure noise of standard deviation ``scale``: X [n, 1], Y [n, 1]."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (n, 1)), scale * rng.standard_normal((n, 1))


def ceiling_warnings(caplog):
    return [r for r in caplog.records if r.name == CEILING_LOGGER and "upper bound" in r.getMessage()]


def test_warn_if_noise_at_ceiling_only_at_the_ceiling(caplog):
    with caplog.at_level(logging.WARNING, logger=CEILING_LOGGER):
        assert not warn_if_noise_at_ceiling(0.5 * NOISE_CEILING, "m")
        assert not ceiling_warnings(caplog)
        assert warn_if_noise_at_ceiling(NOISE_CEILING * (1 - 1e-9), "m")
    (record,) = ceiling_warnings(caplog)
    assert record.getMessage().startswith("m: the noise variance ended at its upper bound")


OVERFLOW_AT_THE_CEILING = "ignore:overflow encountered in expm1:RuntimeWarning"  # paramz's Logistic there


@pytest.mark.filterwarnings(OVERFLOW_AT_THE_CEILING)
@pytest.mark.parametrize("lazy", [False, True], ids=["gpy", "lazy"])
def test_training_warns_when_the_noise_ends_at_its_ceiling(caplog, lazy):
    X, Y = huge_noise_pairs(1e5)  # a noise variance of 1e10 is the fit, beyond the ceiling 1e6
    model = OSGPR(X, Y, GPy.kern.RBF(1), X[:5].copy(), name="loud")
    with caplog.at_level(logging.WARNING, logger=CEILING_LOGGER):
        if lazy:
            lazy_model = LazyOSGPR(model).successor(X, Y, X[:5].copy(), prior=None)
            lazy_model.name = "loud"
            lazy_model.train(50)
            assert not lazy_model.is_built  # the lean path
            noise = lazy_model.noise_variance
        else:
            train(model, 50)
            noise = model.likelihood.variance.item()
    assert noise == pytest.approx(NOISE_CEILING, rel=1e-6)
    assert [r.getMessage().split(":")[0] for r in ceiling_warnings(caplog)] == ["loud"]


@pytest.mark.filterwarnings(OVERFLOW_AT_THE_CEILING)
@pytest.mark.parametrize("lazy", [False, True], ids=["gpy", "lazy"])
def test_training_does_not_warn_below_the_ceiling_or_with_the_noise_held(caplog, lazy):
    X, Y = huge_noise_pairs(1.0)
    loud = Y * 1e5
    at_ceiling = GPy.likelihoods.Gaussian(variance=NOISE_CEILING * (1 - 1e-8))
    quiet = LazyOSGPR(OSGPR(X, Y, GPy.kern.RBF(1), X[:5].copy()))
    held = LazyOSGPR(OSGPR(X, loud, GPy.kern.RBF(1), X[:5].copy(), likelihood=at_ceiling))
    if lazy:
        quiet = quiet.successor(X, Y, X[:5].copy(), prior=None)
        held = held.successor(X, loud, X[:5].copy(), prior=None)
    with caplog.at_level(logging.WARNING, logger=CEILING_LOGGER):
        quiet.train(50)
        held.train(50, hold=True)  # held where it was set, at the ceiling: not checked
    assert held.is_built is not lazy
    assert quiet.noise_variance < 10 and held.noise_variance == pytest.approx(NOISE_CEILING, rel=1e-6)
    assert not ceiling_warnings(caplog)


@pytest.mark.filterwarnings(OVERFLOW_AT_THE_CEILING)
def test_solar_gp_warns_for_unscaled_outputs_and_not_for_scaled_ones(caplog):
    X, Y = huge_noise_pairs(1e5, n=60)
    for scale_outputs, expected in ((False, True), (True, False)):
        caplog.clear()
        model = SolarGP(num_inducing=5, scale_outputs=scale_outputs, max_iters=50, seed=0)
        with caplog.at_level(logging.WARNING, logger=CEILING_LOGGER):
            model.initialize(X[:30], Y[:30])
            model.update(X[30:], Y[30:])
        assert bool(ceiling_warnings(caplog)) is expected
