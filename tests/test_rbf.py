"""solar_gp.gp.rbf: the numpy RBF kernel and its gradients equal GPy's."""

import GPy
import numpy as np
import pytest

from solar_gp.gp.rbf import is_plain_rbf, rbf, rbf_gradients


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(params=["ard", "isotropic"])
def kern(request):
    if request.param == "ard":
        return GPy.kern.RBF(3, ARD=True, variance=1.7, lengthscale=[0.5, 1.0, 2.0])
    return GPy.kern.RBF(3, variance=0.6, lengthscale=0.8)


def test_matrices_equal_gpy(kern, rng):
    X1, X2 = rng.normal(size=(7, 3)), rng.normal(size=(5, 3))
    variance, lengthscale = kern.variance.values[0], kern.lengthscale.values
    np.testing.assert_allclose(rbf(X1, X2, variance, lengthscale), kern.K(X1, X2), rtol=1e-13, atol=1e-15)
    symmetric = rbf(X1, None, variance, lengthscale)
    np.testing.assert_allclose(symmetric, kern.K(X1), rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(np.diag(symmetric), variance)


def test_gradients_equal_gpy(kern, rng):
    X1, X2 = rng.normal(size=(7, 3)), rng.normal(size=(5, 3))
    dL_dK = rng.normal(size=(7, 5))
    variance, lengthscale = kern.variance.values[0], kern.lengthscale.values
    dvariance, dlengthscale, dX1 = rbf_gradients(
        dL_dK, rbf(X1, X2, variance, lengthscale), X1, X2, variance, lengthscale
    )
    kern.update_gradients_full(dL_dK, X1, X2)
    assert dvariance == pytest.approx(kern.variance.gradient[0], rel=1e-12)
    np.testing.assert_allclose(dlengthscale, kern.lengthscale.gradient, rtol=1e-11)
    np.testing.assert_allclose(dX1, kern.gradients_X(dL_dK, X1, X2), rtol=1e-11, atol=1e-14)
    symmetric = dL_dK[:5, :5] + dL_dK[:5, :5].T
    _, _, dX = rbf_gradients(symmetric, rbf(X2, None, variance, lengthscale), X2, X2, variance, lengthscale)
    np.testing.assert_allclose(2.0 * dX, kern.gradients_X(symmetric, X2), rtol=1e-11, atol=1e-14)


def test_which_kernels_are_plain_rbf():
    assert is_plain_rbf(GPy.kern.RBF(2, ARD=True), 2)
    assert not is_plain_rbf(GPy.kern.RBF(2), 3)
    assert not is_plain_rbf(GPy.kern.RBF(1, active_dims=[1]), 2)
    assert not is_plain_rbf(GPy.kern.RBF(2, inv_l=True), 2)
    assert not is_plain_rbf(GPy.kern.Matern52(2), 2)
    assert not is_plain_rbf(GPy.kern.RBF(2) + GPy.kern.White(2), 2)
