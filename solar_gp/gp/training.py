"""How the package trains a GPy model: one BLAS thread, a floor under the noise variance, L-BFGS-B.

Simulated robot data are exact (a pair is FK(q) and q), so the optimiser drives the Gaussian noise
variance towards zero; below about 1e-150 its square underflows and the bound divides by zero (seen on
the Table I spiral). Every model the package trains therefore has its noise variance bounded below by
``NOISE_FLOOR`` (a standard deviation of 1e-4 in the units of the outputs: 0.1 mm at 1 m for the
sin/cos-encoded joint angles).
"""

from __future__ import annotations

import GPy
import paramz

from .linalg import single_threaded_blas

NOISE_FLOOR = 1e-8
NOISE_CEILING = 1e6


def floor_noise(likelihood: GPy.likelihoods.Gaussian, floor: float = NOISE_FLOOR) -> None:
    """Constrain the likelihood's variance to [floor, NOISE_CEILING] (in place), raising it to the floor.

    A likelihood already so constrained (a copy of a floored one, as every streaming update makes) is
    left alone: re-constraining costs two evaluations of the model's bound. So is a fixed variance.
    """
    variance = likelihood.variance
    if variance.is_fixed:
        return
    if variance.item() < floor:
        likelihood.variance = 2.0 * floor
    if not _is_bounded(variance, floor, NOISE_CEILING):
        variance.constrain_bounded(floor, NOISE_CEILING, warning=False)


def _is_bounded(parameter, lower: float, upper: float) -> bool:
    """Whether the (scalar) parameter's only constraint is the logistic transform onto [lower, upper]."""
    transforms = list(parameter.constraints.properties())
    return (
        len(transforms) == 1
        and isinstance(transforms[0], paramz.transformations.Logistic)
        and (transforms[0].lower, transforms[0].upper) == (lower, upper)
    )


def train(model: GPy.core.GP, max_iters: int) -> None:
    """Optimise ``model`` (at most ``max_iters`` iterations; none at 0) with its noise floored."""
    floor_noise(model.likelihood)
    if max_iters > 0:
        with single_threaded_blas():
            model.optimize(max_iters=max_iters)
