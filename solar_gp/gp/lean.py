"""The lean training path: an OSGPR's bound as a plain function of a flat vector, optimised by L-BFGS-B.

GPy's ``optimize`` sets every trial point into the model, which re-runs paramz's bookkeeping and
GPy's kernel calls, and costs several times the bound's own arithmetic at SOLAR-GP's sizes. Here the
bound is a function of the model's ``optimizer_array`` (the free parameters in the transforms' space,
exactly as GPy's optimiser sees them): each trial point is mapped through the model's own transforms
(``f``, ``gradfactor``), the RBF kernel's matrices and gradients are evaluated in numpy
(:mod:`solar_gp.gp.rbf`), and the bound and its matrix gradients come from the one implementation,
:func:`solar_gp.gp.inference.evaluate_bound`. It runs as a GPy optimiser (:class:`LeanLBFGSB`), so
``OSGPR.optimize`` stays GPy's (the run is recorded in ``optimization_runs``); the optimum is written
into the model once, at the end, with the evaluation already made there. See docs/training.md.

Covered: an :class:`~solar_gp.OSGPR` whose kernel is exactly ``GPy.kern.RBF`` (ARD or not, on all
inputs) and whose parameters carry no priors. Anything else is left to GPy's ``optimize``.
:func:`lean_path` switches it off (and the numpy RBF evaluation of ``OSGPR``), for comparisons.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
import scipy.optimize
from GPy.inference.optimization.optimization import Optimizer
from paramz.transformations import __fixed__ as FIXED

from .inference import Bound, StreamingPosterior, StreamingVFE, evaluate_bound, gradient_dict
from .rbf import is_plain_rbf, rbf, rbf_gradients
from .streaming import StreamingPrior

_enabled = True


def lean_path_enabled() -> bool:
    """Whether ``OSGPR`` takes the lean path and evaluates a plain RBF kernel in numpy (the default)."""
    return _enabled


@contextlib.contextmanager
def lean_path(enabled: bool) -> Iterator[bool]:
    """Context manager: the lean path (True) or GPy's kernels and optimiser throughout (False).

    For comparisons, such as ``solar-gp bench update --compare``; the previous setting is restored.
    A process-wide setting, as the jitter is.
    """
    global _enabled
    previous, _enabled = _enabled, bool(enabled)
    try:
        yield _enabled
    finally:
        _enabled = previous


_FAILURES = (np.linalg.LinAlgError, ZeroDivisionError, ValueError)
"""What GPy's optimiser treats as a failed evaluation (an infinite objective), as here."""

_GRADIENT_CLIP = 1e10
"""GPy's optimiser clips the gradient it returns with a failed evaluation to this magnitude."""


class Evaluation(NamedTuple):
    """The bound of an OSGPR evaluated at one setting of its parameters, outside the model."""

    parameters: np.ndarray  # [P] the model's param_array it was evaluated at
    result: tuple[StreamingPosterior, float, dict]  # as StreamingVFE.inference returns them
    gradient: np.ndarray  # [P] d(bound) / d(param_array)


def lean_path_unsupported(model) -> str | None:
    """Why ``model`` cannot take the lean path (a phrase for the log), or None if it can."""
    if not _enabled:
        return "the lean path is switched off (lean_path(False))"
    if not isinstance(getattr(model, "inference_method", None), StreamingVFE):
        return f"the model is a {type(model).__name__}, not an OSGPR"
    if not is_plain_rbf(model.kern, model.input_dim):
        return f"the kernel {model.kern.name!r} is not a plain GPy.kern.RBF"
    if model.priors.size:
        return "parameters carry priors"
    if model.Z.size + model.kern.size + model.likelihood.size != model.size:
        return "the model has parameters besides Z, the kernel's and the noise variance"
    return None


def evaluate_rbf_bound(
    X: np.ndarray,
    Y: np.ndarray,
    Z: np.ndarray,
    variance: float,
    lengthscale: np.ndarray,
    noise_variance: float,
    prior: StreamingPrior | None,
) -> tuple[Bound, float, np.ndarray, np.ndarray]:
    """The bound with an RBF kernel evaluated in numpy, and its gradients with respect to the kernel.

    :param X: [N, d] inputs, Y [N, R] outputs, Z [M_b, d] inducing inputs.
    :param variance: the RBF variance; ``lengthscale`` [d] (ARD) or [1].
    :param noise_variance: the Gaussian noise variance.
    :param prior: the old posterior, or None for the first batch.
    :returns: ``(bound, dL/dvariance, dL/dlengthscale, dL/dZ [M_b, d])``.
    """
    has_old = prior is not None and prior.num_inducing > 0
    Z_a = prior.Z if has_old else X[:0]
    others = np.vstack([Z_a, X])  # [M_a + N, d]: K(Z, others) = [Kba, Kbf]
    M_a = Z_a.shape[0]
    Kbb = rbf(Z, None, variance, lengthscale)
    K_others = rbf(Z, others, variance, lengthscale)  # [M_b, M_a + N]
    Kaa = rbf(Z_a, None, variance, lengthscale) if has_old else None
    bound = evaluate_bound(
        Y,
        noise_variance,
        Kbb,
        K_others[:, M_a:],
        np.full(X.shape[0], variance),
        prior=prior,
        Kba=K_others[:, :M_a],
        Kaa=Kaa,
    )
    dvariance, dlengthscale, dZ = rbf_gradients(bound.dL_dKbb, Kbb, Z, Z, variance, lengthscale)
    dZ = 2.0 * dZ  # K(Z, Z) depends on Z through both arguments, and dL/dKbb is symmetric
    dL_dK_others = np.hstack([bound.dL_dKba, bound.dL_dKbf])
    others_gradients = rbf_gradients(dL_dK_others, K_others, Z, others, variance, lengthscale)
    dvariance += others_gradients[0] + float(np.sum(bound.dL_dKdiag))
    dlengthscale = dlengthscale + others_gradients[1]
    dZ += others_gradients[2]
    if has_old:
        old_gradients = rbf_gradients(bound.dL_dKaa, Kaa, Z_a, Z_a, variance, lengthscale)
        dvariance += old_gradients[0]
        dlengthscale = dlengthscale + old_gradients[1]
    return bound, dvariance, dlengthscale, dZ


def _indices(model, parameters) -> list[np.ndarray]:
    """The positions in ``model.param_array`` of each of ``parameters`` (leaves of the model)."""
    offsets, offset = {}, 0
    for leaf in model.flattened_parameters:
        offsets[id(leaf)] = offset
        offset += leaf.size
    return [np.arange(offsets[id(p)], offsets[id(p)] + p.size) for p in parameters]


class LeanObjective:
    """``x -> (-bound, -d bound / dx)`` for an :class:`~solar_gp.OSGPR` with a plain RBF kernel.

    The same values as GPy's objective and its gradient (``model._objective_grads(x)``) at every x.

    ``x`` is in the space of the model's ``optimizer_array`` ([P_free]); the function reads the model
    once, at construction, and never writes to it.

    :param model: an OSGPR for which :func:`lean_path_unsupported` is None.
    """

    def __init__(self, model):
        reason = lean_path_unsupported(model)
        if reason is not None:
            raise ValueError(f"the lean path cannot optimise this model: {reason}")
        self._X, self._Y, self._prior = np.asarray(model.X), np.asarray(model.Y), model.prior
        self._Z_shape = model.Z.shape
        self._Z_index, self._variance_index, self._lengthscale_index, self._noise_index = _indices(
            model, (model.Z, model.kern.variance, model.kern.lengthscale, model.likelihood.variance)
        )
        self._start = model.param_array.copy()  # [P] the fixed parameters keep these values
        self._free = np.ones(model.size, dtype=bool)
        self._free[model.constraints[FIXED]] = False
        self._transforms = [
            (transform, indices[self._free[indices]])
            for transform, indices in model.constraints.items()
            if transform is not FIXED
        ]
        self._last_gradient = np.array(model.gradient)  # what a failed evaluation reports, as in GPy
        self._allowed_failures = model._allowed_failures
        self._failures = 0
        self.num_evaluations = 0
        self._recent: list[tuple[np.ndarray, Evaluation]] = []

    @property
    def start(self) -> np.ndarray:
        """[P_free] the model's ``optimizer_array`` when the objective was built."""
        return self._to_optimizer(self._start)

    def _to_optimizer(self, parameters: np.ndarray) -> np.ndarray:
        x = parameters.copy()
        for transform, indices in self._transforms:
            x[indices] = transform.finv(parameters[indices])
        return x[self._free]

    def parameters(self, x: np.ndarray) -> np.ndarray:
        """[P] the model's ``param_array`` for the optimiser's point x [P_free] (the transforms' ``f``)."""
        parameters = self._start.copy()
        parameters[self._free] = x
        for transform, indices in self._transforms:
            parameters[indices] = transform.f(parameters[indices])
        return parameters

    def evaluate(self, x: np.ndarray) -> Evaluation:
        """The bound, the posterior and d(bound)/d(param_array) at the optimiser's point x [P_free]."""
        parameters = self.parameters(x)
        bound, dvariance, dlengthscale, dZ = evaluate_rbf_bound(
            self._X,
            self._Y,
            parameters[self._Z_index].reshape(self._Z_shape),
            parameters[self._variance_index][0],
            parameters[self._lengthscale_index],
            parameters[self._noise_index][0],
            self._prior,
        )
        gradient = np.empty_like(parameters)
        gradient[self._Z_index] = dZ.ravel()
        gradient[self._variance_index] = dvariance
        gradient[self._lengthscale_index] = dlengthscale
        gradient[self._noise_index] = bound.dL_ds2
        return Evaluation(parameters, (bound.posterior, bound.log_marginal, gradient_dict(bound)), gradient)

    def _to_optimizer_gradient(self, parameters: np.ndarray, gradient: np.ndarray) -> np.ndarray:
        """d/dx of a [P] gradient with respect to the parameters, through the transforms (``gradfactor``)."""
        gradient = gradient.copy()
        for transform, indices in self._transforms:
            gradient[indices] = transform.gradfactor(parameters[indices], gradient[indices])
        return gradient[self._free]

    def __call__(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """``(-bound, -d bound / dx)`` at x [P_free], as GPy's ``_objective_grads`` returns them.

        A failed evaluation (a matrix not positive definite, ...) returns an infinite objective and the
        last good gradient, clipped, up to the model's allowed number of failures in a row, as GPy does.
        """
        self.num_evaluations += 1
        try:
            evaluation = self.evaluate(x)
        except _FAILURES:
            if self._failures >= self._allowed_failures:
                raise
            self._failures += 1
            gradient = self._to_optimizer_gradient(self.parameters(x), -self._last_gradient)
            return np.inf, np.clip(gradient, -_GRADIENT_CLIP, _GRADIENT_CLIP)
        self._failures = 0
        self._last_gradient = evaluation.gradient
        self._recent = [(x.copy(), evaluation), *self._recent[:3]]
        return -evaluation.result[1], self._to_optimizer_gradient(evaluation.parameters, -evaluation.gradient)

    def evaluated_at(self, x: np.ndarray) -> Evaluation | None:
        """The evaluation made at exactly x, if it is among the last few, else None."""
        for point, evaluation in self._recent:
            if np.array_equal(point, x):
                return evaluation
        return None


class LeanLBFGSB(Optimizer):
    """GPy's L-BFGS-B (its default optimiser: the same scipy call and settings) on the lean path.

    ``model.optimize(optimizer=LeanLBFGSB(max_iters=n))`` on an OSGPR the lean path covers
    (:func:`lean_path_unsupported` is None); ``OSGPR.optimize`` chooses it by default. It minimises the
    model's :class:`LeanObjective` rather than the model's own objective, and leaves the evaluation at
    its optimum with the model, which installs it when GPy's ``optimize`` sets the optimum.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.opt_name = "L-BFGS-B (Scipy implementation), lean path"
        self.model = None  # set by GPy's optimize

    def opt(self, x_init, f_fp=None, f=None, fp=None):
        """Run L-BFGS-B from ``x_init`` [P_free] (the model's ``optimizer_array``); f_fp, f, fp unused."""
        objective = LeanObjective(self.model)
        options = {}
        if self.gtol is not None:
            options["pgtol"] = self.gtol
        if self.bfgs_factor is not None:
            options["factr"] = self.bfgs_factor
        x_opt, _, info = scipy.optimize.fmin_l_bfgs_b(
            objective, x_init, maxfun=self.max_iters, maxiter=self.max_iters, **options
        )
        evaluation = objective.evaluated_at(x_opt)
        if evaluation is None:
            evaluation = objective.evaluate(x_opt)
        self.x_opt = x_opt
        self.f_opt = -evaluation.result[1]
        self.funct_eval = info["funcalls"]
        self.status = ("Converged", "Maximum number of f evaluations reached", "Error")[info["warnflag"]]
        if info["warnflag"] == 2:
            self.status = f"Error{info['task']}"
        self.model.expect_evaluation(evaluation)
