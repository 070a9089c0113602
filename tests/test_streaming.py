"""StreamingPrior: the exact marginal of q(a) on a subset of the old inducing inputs."""

import GPy
import numpy as np
import pytest
from conftest import sine_data

from solar_gp import OSGPR, StreamingPrior


def trained_prior(seed=0, M=12):
    """The streaming prior of an optimised first-batch model on 2-D inputs and 2 outputs."""
    X, Y = sine_data(60, d=2, r=2, seed=seed)
    Z = X[np.random.default_rng(seed).choice(60, M, replace=False)]
    model = OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), Z, likelihood=GPy.likelihoods.Gaussian(variance=0.05))
    model.optimize(max_iters=50)
    return model.update(*sine_data(20, d=2, r=2, seed=seed + 1, low=0.0)).streaming_prior()


@pytest.mark.parametrize("kept", [[3, 0, 7, 5], [11], list(range(12))])
def test_marginal_is_the_exact_marginal_of_q(kept):
    prior = trained_prior()
    marginal = prior.marginal(kept)
    m, S = prior.mean_and_covariance()
    m_s, S_s = marginal.mean_and_covariance()
    np.testing.assert_array_equal(marginal.Z, prior.Z[kept])
    np.testing.assert_array_equal(marginal.Kaa, prior.Kaa[np.ix_(kept, kept)])
    np.testing.assert_allclose(m_s, m[kept], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(S_s, S[np.ix_(kept, kept)], rtol=1e-8, atol=1e-12)


def test_marginal_delta_is_psd_and_the_difference_of_the_precisions():
    """Delta_s = S_ss^-1 - K_ss^-1 >= 0: a sub-block of S <= K lies below the same sub-block of K."""
    prior = trained_prior(seed=2)
    kept = [1, 4, 6, 9, 10]
    marginal = prior.marginal(kept)
    _, S = prior.mean_and_covariance()
    expected = np.linalg.inv(S[np.ix_(kept, kept)]) - np.linalg.inv(prior.Kaa[np.ix_(kept, kept)])
    np.testing.assert_allclose(marginal.Delta, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
    assert np.linalg.eigvalsh(marginal.Delta).min() >= -1e-10 * np.abs(marginal.Delta).max()


def test_marginals_compose():
    """Marginalising in two steps (12 -> 6 -> 3 inducing inputs) equals marginalising at once."""
    prior = trained_prior(seed=3)
    kept = [0, 2, 5, 8, 9, 11]
    twice = prior.marginal(kept).marginal([4, 1, 2])
    once = prior.marginal([9, 2, 5])
    np.testing.assert_array_equal(twice.Z, once.Z)
    np.testing.assert_allclose(twice.Delta, once.Delta, rtol=1e-7, atol=1e-9 * np.abs(once.Delta).max())
    np.testing.assert_allclose(twice.eta, once.eta, rtol=1e-7, atol=1e-9 * np.abs(once.eta).max())
    assert twice.constant == pytest.approx(once.constant, rel=1e-8)


def test_bad_indices_are_rejected():
    prior = trained_prior()
    for indices in ([], [0, 0], [-1], [12]):
        with pytest.raises(ValueError, match="indices"):
            prior.marginal(indices)


def test_marginal_of_an_uninformative_prior_is_uninformative():
    Z = np.linspace(-1, 1, 5)[:, None]
    Kaa = GPy.kern.RBF(1).K(Z) + 1e-6 * np.eye(5)
    marginal = StreamingPrior.uninformative(Z, Kaa, output_dim=2).marginal([1, 3])
    np.testing.assert_allclose(marginal.Delta, 0.0, atol=1e-12)
    np.testing.assert_allclose(marginal.eta, 0.0, atol=1e-12)
