"""The RBF kernel in plain numpy: its matrices and their gradients, for the lean training path.

``k(x, x') = variance * exp(-1/2 sum_q (x_q - x'_q)^2 / l_q^2)``, with one lengthscale per input (ARD)
or one shared lengthscale, exactly as ``GPy.kern.RBF`` defines it. A GPy kernel call costs far more
than this arithmetic at a few dozen inducing inputs; :mod:`solar_gp.gp.lean` evaluates the bound with
these functions instead (see docs/training.md).
"""

from __future__ import annotations

from typing import NamedTuple

import GPy
import numpy as np


def is_plain_rbf(kern, input_dim: int) -> bool:
    """Whether ``kern`` is exactly ``GPy.kern.RBF`` on all ``input_dim`` inputs, lengthscale-parametrised."""
    return (
        type(kern) is GPy.kern.RBF
        and kern.input_dim == input_dim
        and np.array_equal(kern.active_dims, np.arange(input_dim))
        and not kern.useGPU
        and not kern.use_invLengthscale
    )


def rbf(
    X1: np.ndarray, X2: np.ndarray | None, variance: float, lengthscale: np.ndarray, *, num_self: int = 0
) -> np.ndarray:
    """``K(X1, X2)`` [N1, N2] for X1 [N1, d], X2 [N2, d] (None: ``K(X1, X1)``), lengthscale [d] or [1].

    Squared distances as GPy computes them: by expanding the square, clipped at zero, and exactly
    zero on the diagonal of ``K(X1, X1)``.

    :param num_self: N1 when the first N1 rows of X2 are X1 itself: ``K(X1, [X1; X2'])`` in one
        product, its first block's diagonal exactly the variance as with X2 None. 0 otherwise.
    """
    A = X1 / lengthscale
    A_norms = (A**2).sum(1)
    if X2 is None:
        B, B_norms = A, A_norms
    else:
        B = X2 / lengthscale
        B_norms = (B**2).sum(1)
    squared_distance = A_norms[:, None] + B_norms[None, :] - 2.0 * A @ B.T
    if X2 is None:
        np.fill_diagonal(squared_distance, 0.0)
    elif num_self:
        np.fill_diagonal(squared_distance[:, :num_self], 0.0)
    np.maximum(squared_distance, 0.0, out=squared_distance)
    return variance * np.exp(-0.5 * squared_distance)


def rbf_gradients(
    dL_dK: np.ndarray,
    K: np.ndarray,
    X1: np.ndarray,
    X2: np.ndarray,
    variance: float,
    lengthscale: np.ndarray,
    *,
    num_self: int = 0,
) -> tuple[float, np.ndarray, np.ndarray]:
    """``(dL/dvariance, dL/dlengthscale, dL/dX1)`` of ``L(K)`` through ``K = K(X1, X2)``, X2 held fixed.

    :param dL_dK: [N1, N2] the gradient of L with respect to the matrix K.
    :param K: [N1, N2] ``rbf(X1, X2, variance, lengthscale)``.
    :param num_self: N1 when the first N1 rows of X2 are X1 itself (``rbf(..., num_self=N1)``'s K) and
        dL_dK's first [N1, N1] block is symmetric: ``dL/dX1`` then includes that block's dependence on
        X1 through its second argument. 0: X2 is held fixed.
    :returns: a float, an array shaped like ``lengthscale`` and [N1, d]. For a symmetric ``K(X, X)``
        with a symmetric dL_dK, the gradient with respect to X is twice the returned ``dL/dX1``.
    """
    G = dL_dK * K  # [N1, N2]
    row_sums, column_sums = G.sum(1), G.sum(0)
    G_X2 = G @ X2  # [N1, d]
    squared_differences = row_sums @ X1**2 + column_sums @ X2**2 - 2.0 * (X1 * G_X2).sum(0)  # [d]
    dL_dlengthscale = _lengthscale_gradient(squared_differences, lengthscale)
    if num_self:
        G_self = G[:, :num_self]  # symmetric: its second argument's share equals its first's
        row_sums = row_sums + G_self.sum(1)
        G_X2 = G_X2 + G_self @ X1
    dL_dX1 = -(row_sums[:, None] * X1 - G_X2) / lengthscale**2
    return float(G.sum()) / variance, dL_dlengthscale, dL_dX1


class SquaredDifferences:
    """The per-dimension squared differences of inputs held fixed: their RBF matrix at any hyperparameters.

    For the old inducing inputs of a streaming bound, which stay where they are while an optimiser
    changes the lengthscales: their distances are computed once, as direct differences. Holds N^2 d
    floats, d times the matrix itself.

    :param X: [N, d] the fixed inputs.
    """

    def __init__(self, X: np.ndarray):
        N, d = X.shape
        self._differences = ((X[:, None, :] - X[None, :, :]) ** 2).reshape(N * N, d)  # [N^2, d]
        self.num_inputs = N

    def K(self, variance: float, lengthscale: np.ndarray) -> np.ndarray:
        """[N, N] ``rbf(X, None, variance, lengthscale)``, with lengthscale [d] or [1]."""
        weights = np.broadcast_to(lengthscale**-2.0, (self._differences.shape[1],))
        squared_distance = (self._differences @ weights).reshape(self.num_inputs, self.num_inputs)
        return variance * np.exp(-0.5 * squared_distance)

    def gradients(
        self, dL_dK: np.ndarray, K: np.ndarray, variance: float, lengthscale: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """``(dL/dvariance, dL/dlengthscale)`` of ``L(K)`` through ``K = self.K(variance, lengthscale)``."""
        G = dL_dK * K
        squared_differences = G.ravel() @ self._differences  # [d]
        return float(G.sum()) / variance, _lengthscale_gradient(squared_differences, lengthscale)


def _lengthscale_gradient(squared_differences: np.ndarray, lengthscale: np.ndarray) -> np.ndarray:
    """dL/dlengthscale (shaped like ``lengthscale``, [d] or [1]) from ``sum_ij G_ij (x_iq - x'_jq)^2`` [d]."""
    if lengthscale.size == 1:
        return squared_differences.sum(keepdims=True) / lengthscale**3
    return squared_differences / lengthscale**3


class RBFParameters(NamedTuple):
    """An RBF kernel as its values: what a GPy kernel call gives, without the GPy kernel.

    ``K`` and ``Kdiag`` have the signatures of a GPy kernel's, so GPy's ``Posterior._raw_predict``
    can predict with it.
    """

    variance: float
    lengthscale: np.ndarray  # [d] (ARD) or [1]

    def K(self, X1: np.ndarray, X2: np.ndarray | None = None) -> np.ndarray:
        """[N1, N2] ``K(X1, X2)`` (``K(X1, X1)`` when X2 is None)."""
        return rbf(X1, X2, self.variance, self.lengthscale)

    def Kdiag(self, X: np.ndarray) -> np.ndarray:
        """[N] the diagonal of ``K(X, X)``: the variance."""
        return np.full(X.shape[0], self.variance)
