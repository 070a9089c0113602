"""How the package trains a GPy model: one BLAS thread, a floor under the noise variance (and a warning
when it ends at its ceiling), bounded inducing inputs, L-BFGS-B.

Simulated robot data are exact (a pair is FK(q) and q), so the optimiser drives the Gaussian noise
variance towards zero; below about 1e-150 its square underflows and the bound divides by zero (seen on
the Table I spiral). Every model the package trains therefore has its noise variance bounded below by
``NOISE_FLOOR`` (a standard deviation of 1e-4 in the units of the outputs: 0.1 mm at 1 m for the
sin/cos-encoded joint angles).
"""

from __future__ import annotations

import logging

import GPy
import numpy as np
import paramz

from .linalg import single_threaded_blas

logger = logging.getLogger(__name__)

NOISE_FLOOR = 1e-8
NOISE_CEILING = 1e6
CEILING_TOLERANCE = 1e-6
"""A noise variance within this fraction of ``NOISE_CEILING`` has ended at the ceiling."""


def floor_noise(likelihood: GPy.likelihoods.Gaussian, floor: float = NOISE_FLOOR) -> None:
    """Constrain the likelihood's variance to [floor, NOISE_CEILING] (in place), raising it to the floor.

    A likelihood already so constrained (a copy of a floored one, as every streaming update makes) is
    left alone: re-constraining costs two evaluations of the model's bound. So is a fixed variance.
    """
    variance = likelihood.variance
    if variance.is_fixed:
        return
    if variance.item() < floor:
        likelihood.variance = floored_noise_variance(variance.item(), floor)
    if not is_noise_floored(likelihood, floor):
        variance.constrain_bounded(floor, NOISE_CEILING, warning=False)


def floored_noise_variance(value: float, floor: float = NOISE_FLOOR) -> float:
    """The noise variance :func:`floor_noise` sets: ``value``, or twice the floor when it is below it."""
    return 2.0 * floor if value < floor else value


def is_noise_floored(likelihood: GPy.likelihoods.Gaussian, floor: float = NOISE_FLOOR) -> bool:
    """Whether the likelihood's variance is constrained (only) to [floor, NOISE_CEILING], logistically."""
    transforms = list(likelihood.variance.constraints.properties())
    return (
        len(transforms) == 1
        and isinstance(transforms[0], paramz.transformations.Logistic)
        and (transforms[0].lower, transforms[0].upper) == (floor, NOISE_CEILING)
    )


def warn_if_noise_at_ceiling(variance: float, name: str) -> bool:
    """Log a warning if an optimised noise variance ended at ``NOISE_CEILING``; return whether it did.

    A variance pinned there means the model explains its outputs as noise larger than the bound
    allows, and its predictions are then of little use: outputs far from unit scale do this (SolarGP's
    ``scale_outputs`` learns them at unit scale).
    """
    at_ceiling = variance >= NOISE_CEILING * (1.0 - CEILING_TOLERANCE)
    if at_ceiling:
        logger.warning(
            "%s: the noise variance ended at its upper bound %g: the outputs vary far more than the "
            "bound allows; scale them to about unit size (SolarGP(scale_outputs=True) does)",
            name,
            NOISE_CEILING,
        )
    return at_ceiling


def bound_inducing_inputs(model: GPy.core.SparseGP, low: np.ndarray, high: np.ndarray) -> None:
    """Clip the model's inducing inputs into the box [low, high] and bound them there for optimisation.

    Each column ``j`` of ``Z`` gets paramz's logistic transform onto ``[low_j, high_j]``. The model is
    evaluated once (twice if some inducing input had to be clipped). In place.

    :param model: a GPy sparse GP (its ``Z`` is [M, d]).
    :param low: [d].
    :param high: [d], each entry above ``low``'s.
    """
    clipped = np.clip(model.Z.values, low, high)
    if not np.array_equal(clipped, model.Z.values):
        model.Z[:] = clipped
    model.update_model(False)  # one evaluation for all columns, not one per column
    for j in range(model.Z.shape[1]):
        model.Z[:, j].constrain_bounded(low[j], high[j], warning=False)
    model.update_model(True)


def train(model: GPy.core.GP, max_iters: int) -> None:
    """Optimise ``model`` (at most ``max_iters`` iterations; none at 0) with its noise floored."""
    floor_noise(model.likelihood)
    if max_iters > 0:
        with single_threaded_blas():
            model.optimize(max_iters=max_iters)
