"""solar_gp.local.fallback_share: leave-one-out evidence pooled across the local models."""

import GPy
import numpy as np
import pytest
from scipy.special import expit

from solar_gp import OSGPR
from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.local.fallback_share import MIN_SCORED_MODELS, log_error_ratios, mean_log_ratio, pooled_shares
from solar_gp.local.reservoir import PairReservoir


def test_no_share_until_enough_models_have_kept_pairs():
    rng = np.random.default_rng(0)
    ratios = [rng.normal(3.0, 0.1, size=10) for _ in range(MIN_SCORED_MODELS - 1)] + [np.empty(0)] * 3
    np.testing.assert_array_equal(pooled_shares(ratios), np.zeros(MIN_SCORED_MODELS + 2))
    assert mean_log_ratio(ratios) is None
    np.testing.assert_allclose(mean_log_ratio(ratios, min_models=1), np.concatenate(ratios).mean())
    assert np.all(pooled_shares(ratios, min_models=MIN_SCORED_MODELS - 1)[: MIN_SCORED_MODELS - 1] > 0.99)


def test_models_alike_share_the_pooled_evidence():
    """Model means that differ no more than their noise explains are shrunk all the way to the grand
    mean: every model's share is then ``expit(n_k rbar / 2)``."""
    ratios = [
        np.array([0.1, -0.1, 0.3]),
        np.array([0.2, 0.0, 0.1]),
        np.array([0.0, 0.3, 0.0, 0.1]),
        np.array([0.1, 0.1]),
    ]
    grand = np.concatenate(ratios).mean()
    expected = [expit(0.5 * r.size * grand) for r in ratios]
    np.testing.assert_allclose(pooled_shares(ratios), expected, rtol=1e-12)


def test_a_model_unlike_the_rest_keeps_its_own_evidence():
    """Four models whose local fits beat the base model's (log ratio -2) and one that is far worse
    (+3): the odd one is given to the base model, the others stay local."""
    rng = np.random.default_rng(1)
    ratios = [rng.normal(-2.0, 0.3, size=20) for _ in range(4)] + [rng.normal(3.0, 0.3, size=20)]
    shares = pooled_shares(ratios)
    assert np.all(shares[:4] < 1e-6) and shares[4] > 1 - 1e-6
    within = np.mean([r.var(ddof=1) for r in ratios])
    between = np.var([r.mean() for r in ratios]) - within / 20
    shrinkage = between / (between + within / 20)
    grand = np.concatenate(ratios).mean()
    np.testing.assert_allclose(
        shares, expit(10 * (grand + shrinkage * (np.array([r.mean() for r in ratios]) - grand))), rtol=1e-12
    )


def model(X, Y, noise=0.01):
    kernel = GPy.kern.RBF(1, variance=1.0, lengthscale=0.7)
    return LazyOSGPR(OSGPR(X, Y, kernel, X[::3].copy(), likelihood=GPy.likelihoods.Gaussian(variance=noise)))


def test_log_error_ratios_compare_leave_one_out_errors_at_each_models_pairs():
    rng = np.random.default_rng(2)
    X = np.sort(rng.uniform(-3, 3, size=(24, 1)), axis=0)
    Y = np.sin(X) + 0.05 * rng.normal(size=X.shape)
    base = model(X, Y)
    reservoir = PairReservoir.empty(1, 1, size=30).offered(X, Y, 0, rng)
    reservoir = reservoir.offered(X, Y, 1, rng).offered(X[:0], Y[:0], 2, rng)
    wrong = model(X, -Y)
    ratios = log_error_ratios(base, (model(X, Y), wrong, base), reservoir)
    np.testing.assert_allclose(ratios[0], 0.0, atol=1e-9)  # the same model as the base
    assert np.all(ratios[1] > 2.0) and ratios[2].shape == (0,)
    assert pooled_shares([*ratios, ratios[0], ratios[0]]).shape == (5,)


@pytest.mark.parametrize("size", [1, 2])
def test_pooled_shares_of_single_pairs_are_defined(size):
    shares = pooled_shares([np.full(size, v) for v in (0.5, 0.4, 0.6, 0.5)])
    assert np.all(np.isfinite(shares)) and np.all((shares > 0.5) & (shares < 1.0))
