"""Shared fixtures: seeded data, the kernels every GP test is parametrized over, jitter control."""

import GPy
import numpy as np
import pytest

from solar_gp.gp import linalg

KERNELS = {
    "rbf_ard": lambda d: GPy.kern.RBF(d, ARD=True, lengthscale=np.linspace(0.8, 1.4, d)),
    "matern52": lambda d: GPy.kern.Matern52(d, lengthscale=1.1),
    "rbf_plus_linear": lambda d: GPy.kern.RBF(d, lengthscale=1.2) + GPy.kern.Linear(d, variances=0.3),
}


@pytest.fixture(params=sorted(KERNELS))
def make_kernel(request):
    """A factory ``make_kernel(d)`` for each kernel family the GP tests cover."""
    return KERNELS[request.param]


@pytest.fixture
def small_jitter():
    """Run the test at jitter 1e-10 (exactness checks), restoring the package default afterwards."""
    with linalg.jitter(1e-10):
        yield 1e-10


def sine_data(n, d=2, r=1, *, seed=0, low=-3.0, high=3.0, noise=0.1):
    """Seeded smooth test data: X [n, d] uniform, Y [n, r] sums of sines plus Gaussian noise."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(low, high, (n, d))
    phases = np.arange(r)[None, :]
    Y = np.sin(X.sum(1, keepdims=True) + phases) + 0.5 * np.cos(X[:, :1] * (1 + phases))
    return X, Y + noise * rng.standard_normal((n, r))
