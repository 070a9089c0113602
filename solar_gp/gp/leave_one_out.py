"""Leave-one-out predictions of a sparse variational GP at pairs it has learned.

Under the collapsed bound a pair ``(x_i, y_i)`` enters ``q(u)`` through one Gaussian factor
``N(y_i; a_i' u, s2)``, ``a_i = Kzz^-1 k(Z, x_i)``. Dividing that factor out of the posterior of
``g_i = a_i' u`` (mean ``m_i``, variance ``s_i = a_i' S a_i``) leaves the cavity

    precision  1 / c_i = 1 / s_i - 1 / s2,    mean  mu_i = c_i (m_i / s_i - y_i / s2),

and the leave-one-out predictive of ``y_i`` is ``N(mu_i, c_i + k(x_i, x_i) - a_i' k(Z, x_i) + s2)``:
the model's prediction at ``x_i`` had it learned every pair but that one, with its inducing inputs and
hyperparameters held (docs/maths.md). For a pair learned in an earlier batch of a streaming model the
factor has been folded into the old posterior, and the cavity is an approximation; where it is not a
proper density (``s_i >= s2``, or ``s_i = 0``) the model's own prediction is used.
"""

from __future__ import annotations

import numpy as np

from .linalg import solve_lower
from .rbf import rbf


def leave_one_out_predictive(model, X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leave-one-out predictive ``(mean [N, R], var [N])`` of y at pairs ``(X [N, d], Y [N, R])`` the
    model has learned, in the units the model learns.

    :param model: a :class:`~solar_gp.gp.lazy.LazyOSGPR` (or any model of the same ``Z``, ``rbf``,
        ``posterior``, ``noise_variance`` and ``predict``).
    """
    Z, posterior = model.Z, model.posterior
    parameters = model.rbf
    if parameters is None:
        kern = model.model.kern
        Kzx, Kxx = kern.K(Z, X), kern.Kdiag(X)
    else:
        Kzx = rbf(Z, X, parameters.variance, parameters.lengthscale)
        Kxx = np.full(X.shape[0], parameters.variance)
    nystrom = np.sum(solve_lower(posterior.K_chol, Kzx) ** 2, axis=0)  # k' Kzz^-1 k, [N]
    s = np.maximum(nystrom - np.einsum("mn,mk,kn->n", Kzx, posterior.woodbury_inv, Kzx), 0.0)
    mean, _ = model.predict(X, include_likelihood=False)
    s2 = model.noise_variance
    proper = (s > 0.0) & (s < s2)
    safe = np.where(proper, s, 1.0)
    cavity = np.where(proper, safe * s2 / (s2 - safe), s)
    cavity_mean = np.where(proper[:, None], cavity[:, None] * (mean / safe[:, None] - Y / s2), mean)
    return cavity_mean, cavity + np.maximum(Kxx - nystrom, 0.0) + s2


def leave_one_out_squared_error(model, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """[N] the squared error of the leave-one-out mean at each pair, averaged over the outputs."""
    mean, _ = leave_one_out_predictive(model, X, Y)
    return np.mean((Y - mean) ** 2, axis=1)
