"""solar_gp.gp.rbf: the numpy RBF kernel and its gradients equal GPy's."""

import GPy
import numpy as np
import pytest

from solar_gp.gp.rbf import SquaredDifferences, is_plain_rbf, rbf, rbf_gradients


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


def test_matrix_with_self_is_both_blocks_in_one(kern, rng):
    X1, X2 = rng.normal(size=(6, 3)), rng.normal(size=(4, 3))
    variance, lengthscale = kern.variance.values[0], kern.lengthscale.values
    K = rbf(X1, np.vstack([X1, X2]), variance, lengthscale, num_self=6)
    np.testing.assert_allclose(K[:, :6], kern.K(X1), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(K[:, 6:], kern.K(X1, X2), rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(np.diag(K[:, :6]), variance)


def test_gradients_with_self_count_both_arguments(kern, rng):
    """K(X1, [X1; X2]) moves with X1 through both arguments of its first block: GPy's sum of both."""
    X1, X2 = rng.normal(size=(6, 3)), rng.normal(size=(4, 3))
    B = rng.normal(size=(6, 6))
    dL_dKself, dL_dKother = B + B.T, rng.normal(size=(6, 4))
    variance, lengthscale = kern.variance.values[0], kern.lengthscale.values
    columns = np.vstack([X1, X2])
    K = rbf(X1, columns, variance, lengthscale, num_self=6)
    dL_dK = np.hstack([dL_dKself, dL_dKother])
    dvariance, dlengthscale, dX1 = rbf_gradients(dL_dK, K, X1, columns, variance, lengthscale, num_self=6)
    kern.update_gradients_full(dL_dKself, X1)
    expected = kern.gradient.copy()
    kern.update_gradients_full(dL_dKother, X1, X2)
    expected += kern.gradient
    assert dvariance == pytest.approx(expected[0], rel=1e-12)
    np.testing.assert_allclose(dlengthscale, expected[1:], rtol=1e-11)
    expected_dX1 = kern.gradients_X(dL_dKself, X1) + kern.gradients_X(dL_dKother, X1, X2)
    np.testing.assert_allclose(dX1, expected_dX1, rtol=1e-11, atol=1e-13)


def test_squared_differences_give_the_matrix_and_its_gradients(kern, rng):
    X = rng.normal(size=(7, 3))
    B = rng.normal(size=(7, 7))
    dL_dK = B + B.T
    variance, lengthscale = kern.variance.values[0], kern.lengthscale.values
    differences = SquaredDifferences(X)
    K = differences.K(variance, lengthscale)
    np.testing.assert_allclose(K, kern.K(X), rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(np.diag(K), variance)
    dvariance, dlengthscale = differences.gradients(dL_dK, K, variance, lengthscale)
    kern.update_gradients_full(dL_dK, X)
    assert dvariance == pytest.approx(kern.variance.gradient[0], rel=1e-12)
    np.testing.assert_allclose(dlengthscale, kern.lengthscale.gradient, rtol=1e-11)


def test_which_kernels_are_plain_rbf():
    assert is_plain_rbf(GPy.kern.RBF(2, ARD=True), 2)
    assert not is_plain_rbf(GPy.kern.RBF(2), 3)
    assert not is_plain_rbf(GPy.kern.RBF(1, active_dims=[1]), 2)
    assert not is_plain_rbf(GPy.kern.RBF(2, inv_l=True), 2)
    assert not is_plain_rbf(GPy.kern.Matern52(2), 2)
    assert not is_plain_rbf(GPy.kern.RBF(2) + GPy.kern.White(2), 2)
