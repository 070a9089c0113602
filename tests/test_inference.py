"""solar_gp.gp.inference: the bound's matrix gradients by finite differences, and GPy's inference contract."""

import GPy
import numpy as np
import pytest
from conftest import sine_data

from solar_gp import OSGPR
from solar_gp.gp import linalg
from solar_gp.gp.inference import Bound, StreamingPosterior, StreamingVFE, evaluate_bound


def streaming_inputs(R=2, seed=0):
    """Kernel matrices of a streaming bound: Y, s2, Kbb, Kbf, Kff_diag and the prior, Kba, Kaa."""
    kern = GPy.kern.RBF(2, ARD=True, lengthscale=[0.9, 1.3])
    first = OSGPR(
        *sine_data(30, d=2, r=R, seed=seed), kern.copy(), np.random.default_rng(seed).uniform(-3, 3, (5, 2))
    )
    prior = first.streaming_prior()
    X, Y = sine_data(8, d=2, r=R, seed=seed + 1)
    Z = np.random.default_rng(seed + 2).uniform(-3, 3, (6, 2))
    matrices = {"Kbb": kern.K(Z), "Kbf": kern.K(Z, X), "Kba": kern.K(Z, prior.Z), "Kaa": kern.K(prior.Z)}
    return Y, 0.07, matrices, kern.Kdiag(X), prior


def bound_of(Y, s2, K, Kff_diag, prior):
    """evaluate_bound on the matrices ``K`` (a dict of Kbb, Kbf, Kba, Kaa)."""
    return evaluate_bound(Y, s2, K["Kbb"], K["Kbf"], Kff_diag, prior=prior, Kba=K["Kba"], Kaa=K["Kaa"])


@pytest.mark.parametrize("R", [1, 3])
@pytest.mark.parametrize("name", ["Kbb", "Kbf", "Kba", "Kaa", "s2"])
def test_matrix_gradients_match_central_differences(name, R):
    Y, s2, matrices, Kff_diag, prior = streaming_inputs(R)

    def bound(step):
        K = dict(matrices)
        noise = s2
        if name == "s2":
            noise = s2 + step
        else:
            K[name] = K[name] + step * direction
        return bound_of(Y, noise, K, Kff_diag, prior)

    rng = np.random.default_rng(4)
    direction = None if name == "s2" else rng.normal(size=matrices[name].shape)
    if name in ("Kbb", "Kaa"):
        direction = direction + direction.T  # the matrix stays symmetric
    h = 1e-6
    numeric = (bound(h).log_marginal - bound(-h).log_marginal) / (2 * h)
    at = bound(0.0)
    analytic = at.dL_ds2 if name == "s2" else float(np.sum(getattr(at, f"dL_d{name}") * direction))
    assert analytic == pytest.approx(numeric, rel=1e-5, abs=1e-6)


def test_diagonal_gradient_is_the_derivative_in_kff():
    Y, s2, matrices, Kff_diag, prior = streaming_inputs()
    h = 1e-6
    values = [bound_of(Y, s2, matrices, Kff_diag + step, prior).log_marginal for step in (h, -h)]
    at = bound_of(Y, s2, matrices, Kff_diag, prior)
    assert np.sum(at.dL_dKdiag) == pytest.approx((values[0] - values[1]) / (2 * h), rel=1e-6)


def test_inference_keeps_gpys_contract():
    """``inference(kern, X, Z, likelihood, Y)`` returns (posterior, log marginal, gradient dict) only."""
    X, Y = sine_data(20, d=2, r=2, seed=5)
    model = OSGPR(X, Y, GPy.kern.RBF(2), X[:5].copy())
    result = StreamingVFE().inference(model.kern, X, X[:5].copy(), model.likelihood, Y)
    assert len(result) == 3
    posterior, log_marginal, grad_dict = result
    assert isinstance(posterior, StreamingPosterior)
    assert log_marginal == pytest.approx(model.log_likelihood(), rel=1e-12)
    assert set(grad_dict) == {"dL_dKbb", "dL_dKbf", "dL_dKba", "dL_dKaa", "dL_dKdiag", "dL_dthetaL"}
    assert all(isinstance(value, (float, np.ndarray)) for value in grad_dict.values())
    assert grad_dict["dL_dKba"].shape == (5, 0) and grad_dict["dL_dKaa"].shape == (0, 0)


def test_posterior_is_built_once_when_asked_for_and_matches_its_closed_form():
    """The bound's posterior is made on first access (an optimiser's trial points never need it), once."""
    Y, s2, matrices, Kff_diag, prior = streaming_inputs()
    bound = bound_of(Y, s2, matrices, Kff_diag, prior)
    assert isinstance(bound, Bound)
    posterior = bound.posterior
    assert bound.posterior is posterior
    Kbb = linalg.add_jitter(matrices["Kbb"])
    Kba = matrices["Kba"]
    T = Kbb + matrices["Kbf"] @ matrices["Kbf"].T / s2 + Kba @ prior.Delta @ Kba.T
    c = matrices["Kbf"] @ Y / s2 + Kba @ prior.eta
    woodbury_inv = np.linalg.inv(Kbb) - np.linalg.inv(T)
    np.testing.assert_allclose(posterior.woodbury_inv, woodbury_inv, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(posterior.woodbury_vector, np.linalg.solve(T, c), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(posterior.eta, np.linalg.solve(Kbb, c), rtol=1e-8, atol=1e-10)


def test_posterior_hands_on_its_natural_parameters():
    Y, s2, matrices, Kff_diag, prior = streaming_inputs()
    bound = bound_of(Y, s2, matrices, Kff_diag, prior)
    Z = np.zeros((6, 2))
    handed_on = bound.posterior.streaming_prior(Z)
    np.testing.assert_array_equal(handed_on.Delta, bound.posterior.Delta)
    np.testing.assert_array_equal(handed_on.eta, bound.posterior.eta)
    np.testing.assert_array_equal(handed_on.Kaa, linalg.add_jitter(matrices["Kbb"]))
    # m_b = Kbb alpha from the Woodbury vector, and the same from the natural parameters.
    m_b, _ = handed_on.mean_and_covariance()
    np.testing.assert_allclose(m_b, handed_on.Kaa @ bound.posterior.woodbury_vector, rtol=1e-8, atol=1e-10)
