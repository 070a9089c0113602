"""Where SOLAR-GP puts the inducing inputs of its models: initial choices and the regions that bound them.

Every model starts from inducing inputs drawn from its own pairs (:func:`initial_inducing_inputs`) and,
at each update, from its previous ones grown towards M with new pairs (:func:`next_inducing_inputs`).
A local model can also be kept in its region: the box ``[low - rho, high + rho]`` around its pairs
(``low``, ``high`` the per-dimension extremes of the pairs it has received, ``rho_j = d_gen /
sqrt(W_j)`` the generation distance of eq. (11) along dimension j, ``d_gen = sqrt(-2 log w_gen)``),
with its inducing inputs bounded to the box while they are optimised (:func:`bound_inducing_inputs`,
which lives with the training in :mod:`solar_gp.gp.training`).
See docs/choices.md.
"""

from __future__ import annotations

import numpy as np

from ..gp.training import bound_inducing_inputs

__all__ = [
    "bound_inducing_inputs",
    "generation_radius",
    "initial_inducing_inputs",
    "next_inducing_inputs",
    "region_box",
    "within_generation_distance",
]


def initial_inducing_inputs(X: np.ndarray, num_inducing: int, rng: np.random.Generator) -> np.ndarray:
    """``min(num_inducing, N)`` distinct rows of X, chosen at random (a new array).

    :param X: [N, d] a model's first inputs.
    :param num_inducing: M.
    :param rng: the generator of the choice.
    """
    return X[rng.choice(X.shape[0], min(num_inducing, X.shape[0]), replace=False)].copy()


def next_inducing_inputs(
    Z: np.ndarray, X_new: np.ndarray, num_inducing: int, refresh_fraction: float, rng: np.random.Generator
) -> np.ndarray:
    """Initial inducing inputs of the next streaming model (SOLAR-GP §III-3).

    The previous inducing inputs, topped up towards ``num_inducing`` with new inputs drawn at random,
    then ``refresh_fraction`` of the previous rows replaced by further new inputs ("incorporating new
    data as part of the initial support points can help bias towards newer data").

    :param Z: [M, d] the previous model's inducing inputs.
    :param X_new: [N, d] the new batch's inputs.
    :param num_inducing: the number of inducing inputs to grow towards.
    :param refresh_fraction: in [0, 1], the fraction of the resulting rows taken from ``X_new``.
    :param rng: the generator of the random choices.
    :returns: [max(M, min(num_inducing, M + N)), d], a new array.
    """
    fresh = X_new[rng.permutation(X_new.shape[0])]
    num_old = Z.shape[0]
    num_top_up = min(max(num_inducing - num_old, 0), fresh.shape[0])
    Z = np.vstack([Z, fresh[:num_top_up]])
    fresh = fresh[num_top_up:]
    num_replaced = min(round(refresh_fraction * Z.shape[0]), num_old, fresh.shape[0])
    if num_replaced:
        Z[rng.choice(num_old, num_replaced, replace=False)] = fresh[:num_replaced]
    return Z


def generation_radius(W: np.ndarray, w_gen: float) -> np.ndarray:
    """[d] ``rho_j = d_gen / sqrt(W_j)``: how far along dimension j a pair may lie from a center and join it.

    :param W: [d] the diagonal of the metric of eq. (11).
    :param w_gen: the threshold of eq. (11), in (0, 1].
    """
    return np.sqrt(-2.0 * np.log(w_gen) / W)


def within_generation_distance(points: np.ndarray, X: np.ndarray, W: np.ndarray, w_gen: float) -> np.ndarray:
    """[P] whether each point would join a model centered on some row of X (eq. 11: ``w >= w_gen``).

    :param points: [P, d].
    :param X: [N, d].
    :param W: [d] the diagonal of the metric.
    :param w_gen: the threshold of eq. (11).
    """
    diff = points[:, None, :] - X[None, :, :]  # [P, N, d]
    return np.min(np.einsum("pnd,d->pn", diff * diff, W), axis=1) <= -2.0 * np.log(w_gen)


def region_box(extent: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)``, each [d]: a model's region, its pairs' extremes ``extent`` [2, d] widened by rho."""
    return extent[0] - rho, extent[1] + rho
