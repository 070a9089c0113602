"""The lean training path: an OSGPR's bound as a plain function of a flat vector, optimised by L-BFGS-B.

GPy's ``optimize`` sets every trial point into the model, which re-runs paramz's bookkeeping and
GPy's kernel calls, and costs several times the bound's own arithmetic at SOLAR-GP's sizes. Here the
bound is a function of the optimiser's point (:class:`LeanObjective`: the free parameters in the
transforms' space, exactly as GPy's optimiser sees a model's ``optimizer_array``): each trial point is
mapped through paramz's transforms (``f``, ``gradfactor``), the RBF kernel's matrices and gradients
are evaluated in numpy (:mod:`solar_gp.gp.rbf`), and the bound and its matrix gradients come from the
one implementation, :func:`solar_gp.gp.inference.evaluate_bound`. The objective is built from plain
arrays (a GPy model's with :meth:`LeanObjective.of_model`, or a model not built yet's, see
:mod:`solar_gp.gp.lazy`), and :func:`minimize` is the one L-BFGS-B call. For a GPy model it runs as a
GPy optimiser (:class:`LeanLBFGSB`), so ``OSGPR.optimize`` stays GPy's (the run is recorded in
``optimization_runs``); the optimum is written into the model once, at the end, with the evaluation
already made there. See docs/training.md.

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
from .rbf import SquaredDifferences, is_plain_rbf, rbf, rbf_gradients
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
    bound: Bound  # the bound and its gradients with respect to the kernel matrices
    gradient: np.ndarray  # [P] d(bound) / d(param_array)

    @property
    def result(self) -> tuple[StreamingPosterior, float, dict]:
        """``(posterior, bound, gradients)``, as ``StreamingVFE.inference`` returns them."""
        return self.bound.posterior, self.bound.log_marginal, gradient_dict(self.bound)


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
    expected = (model.Z, model.kern.variance, model.kern.lengthscale, model.likelihood.variance)
    if [id(p) for p in model.flattened_parameters] != [id(p) for p in expected]:
        return "the model's parameters are not exactly Z, the kernel's and the noise variance, in this order"
    return None


class FixedInputs(NamedTuple):
    """What stays fixed in a bound's kernel matrices while an optimiser moves Z and the hyperparameters.

    ``columns`` [M_a + N, d] are the inputs of ``K(Z, columns) = [Kba, Kbf]``: the old inducing inputs
    above the batch X; ``old`` the old inducing inputs' squared differences (None without any).
    """

    columns: np.ndarray
    old: SquaredDifferences | None

    @classmethod
    def of(cls, X: np.ndarray, prior: StreamingPrior | None) -> FixedInputs:
        """The fixed inputs of a bound on batch X [N, d] with the old posterior ``prior``."""
        if prior is None or prior.num_inducing == 0:
            return cls(np.vstack([X[:0], X]), None)
        return cls(np.vstack([prior.Z, X]), SquaredDifferences(prior.Z))


def evaluate_rbf_bound(
    X: np.ndarray,
    Y: np.ndarray,
    Z: np.ndarray,
    variance: float,
    lengthscale: np.ndarray,
    noise_variance: float,
    prior: StreamingPrior | None,
    *,
    fixed: FixedInputs | None = None,
) -> tuple[Bound, float, np.ndarray, np.ndarray]:
    """The bound with an RBF kernel evaluated in numpy, and its gradients with respect to the kernel.

    One kernel product gives ``K(Z, [Z; Z_a; X]) = [Kbb, Kba, Kbf]`` and one gradient call takes all
    three back; ``Kaa`` comes from the old inducing inputs' squared differences.

    :param X: [N, d] inputs, Y [N, R] outputs, Z [M_b, d] inducing inputs.
    :param variance: the RBF variance; ``lengthscale`` [d] (ARD) or [1].
    :param noise_variance: the Gaussian noise variance.
    :param prior: the old posterior, or None for the first batch.
    :param fixed: ``FixedInputs.of(X, prior)``, when the caller keeps it.
    :returns: ``(bound, dL/dvariance, dL/dlengthscale, dL/dZ [M_b, d])``.
    """
    fixed = FixedInputs.of(X, prior) if fixed is None else fixed
    M_b, M_a = Z.shape[0], fixed.columns.shape[0] - X.shape[0]
    columns = np.vstack([Z, fixed.columns])
    K = rbf(Z, columns, variance, lengthscale, num_self=M_b)  # [M_b, M_b + M_a + N]
    Kaa = fixed.old.K(variance, lengthscale) if fixed.old is not None else None
    bound = evaluate_bound(
        Y,
        noise_variance,
        K[:, :M_b],
        K[:, M_b + M_a :],
        np.full(X.shape[0], variance),
        prior=prior,
        Kba=K[:, M_b : M_b + M_a],
        Kaa=Kaa,
    )
    dL_dK = np.hstack([bound.dL_dKbb, bound.dL_dKba, bound.dL_dKbf])
    dvariance, dlengthscale, dZ = rbf_gradients(dL_dK, K, Z, columns, variance, lengthscale, num_self=M_b)
    dvariance += float(np.sum(bound.dL_dKdiag))
    if fixed.old is not None:
        old_dvariance, old_dlengthscale = fixed.old.gradients(bound.dL_dKaa, Kaa, variance, lengthscale)
        dvariance += old_dvariance
        dlengthscale = dlengthscale + old_dlengthscale
    return bound, dvariance, dlengthscale, dZ


class ParameterLayout(NamedTuple):
    """Where Z, the RBF variance, its lengthscales and the noise variance sit in an OSGPR's ``param_array``.

    GPy's order for a sparse GP with an RBF kernel and a Gaussian likelihood: ``[Z (row by row),
    variance, lengthscale, noise variance]``, ``P = M d + 1 + L + 1`` entries.
    """

    Z_shape: tuple[int, int]  # (M, d)
    num_lengthscales: int  # L: d (ARD) or 1

    @property
    def size(self) -> int:
        """P, the number of parameters."""
        return self.Z_shape[0] * self.Z_shape[1] + self.num_lengthscales + 2

    @property
    def Z(self) -> slice:
        """The entries of Z, row by row."""
        return slice(0, self.Z_shape[0] * self.Z_shape[1])

    @property
    def variance(self) -> int:
        """The entry of the kernel variance."""
        return self.Z.stop

    @property
    def lengthscale(self) -> slice:
        """The entries of the lengthscales."""
        return slice(self.variance + 1, self.variance + 1 + self.num_lengthscales)

    @property
    def noise(self) -> int:
        """The entry of the noise variance."""
        return self.lengthscale.stop


Constraints = tuple[tuple[object, np.ndarray], ...]
"""paramz's constraints of a parameter vector: ``(transform, indices [P_t])``, ``__fixed__`` included."""


class LeanObjective:
    """``x -> (-bound, -d bound / dx)`` for an OSGPR with a plain RBF kernel, as plain arrays.

    The same values as GPy's objective and its gradient (``model._objective_grads(x)``) at every x.
    ``x`` [P_free] is in the space of the model's ``optimizer_array``: the free parameters mapped
    through the constraints' inverse transforms, exactly as GPy's optimiser sees them.

    :param X: [N, d] inputs; ``Y`` [N, R] outputs.
    :param prior: the old posterior, or None for a first batch.
    :param parameters: [P] the parameters (``param_array``) to start from; fixed ones keep these values.
    :param layout: where each parameter sits in ``parameters``.
    :param constraints: the transforms of the parameters (paramz's, ``__fixed__`` included).
    :param allowed_failures: failed evaluations in a row tolerated, as paramz's ``_allowed_failures``.
    :param last_gradient: [P] d(bound)/d(parameters) at ``parameters``, reported (clipped) with a
        failed evaluation as GPy does; evaluated at ``parameters`` when first needed if None.
    """

    def __init__(
        self,
        X: np.ndarray,
        Y: np.ndarray,
        prior: StreamingPrior | None,
        parameters: np.ndarray,
        layout: ParameterLayout,
        constraints: Constraints,
        *,
        allowed_failures: int = 10,
        last_gradient: np.ndarray | None = None,
    ):
        self._X, self._Y, self._prior = X, Y, prior
        self._fixed = FixedInputs.of(X, prior)  # the same at every evaluation
        self._layout = layout
        self._start = np.array(parameters, dtype=float)  # [P]
        self._free = np.ones(layout.size, dtype=bool)
        self._transforms = []
        for transform, indices in constraints:
            if transform is FIXED:
                self._free[indices] = False
        for transform, indices in constraints:
            if transform is not FIXED:
                self._transforms.append((transform, indices[self._free[indices]]))
        self._all_free = bool(self._free.all())
        self._last_gradient = last_gradient
        self._allowed_failures = allowed_failures
        self._failures = 0
        self.num_evaluations = 0
        self._recent: list[tuple[np.ndarray, Evaluation]] = []

    @classmethod
    def of_model(cls, model) -> LeanObjective:
        """The objective of an OSGPR for which :func:`lean_path_unsupported` is None (read, not written)."""
        reason = lean_path_unsupported(model)
        if reason is not None:
            raise ValueError(f"the lean path cannot optimise this model: {reason}")
        return cls(
            np.asarray(model.X),
            np.asarray(model.Y),
            model.prior,
            model.param_array,
            ParameterLayout(model.Z.shape, model.kern.lengthscale.size),
            tuple(model.constraints.items()),
            allowed_failures=model._allowed_failures,
            last_gradient=np.array(model.gradient),
        )

    @property
    def start(self) -> np.ndarray:
        """[P_free] the optimiser's point of the starting parameters (the model's ``optimizer_array``)."""
        x = self._start.copy()
        for transform, indices in self._transforms:
            x[indices] = transform.finv(self._start[indices])
        return x[self._free]

    @property
    def num_free(self) -> int:
        """P_free, the size of x."""
        return int(self._free.sum())

    def parameters(self, x: np.ndarray) -> np.ndarray:
        """[P] the ``param_array`` for the optimiser's point x [P_free] (the transforms' ``f``)."""
        if self._all_free:
            parameters = np.array(x, dtype=float)
        else:
            parameters = self._start.copy()
            parameters[self._free] = x
        for transform, indices in self._transforms:
            parameters[indices] = transform.f(parameters[indices])
        return parameters

    def evaluate_parameters(self, parameters: np.ndarray) -> Evaluation:
        """The bound, the posterior and d(bound)/d(param_array) at ``parameters`` [P]."""
        layout = self._layout
        bound, dvariance, dlengthscale, dZ = evaluate_rbf_bound(
            self._X,
            self._Y,
            parameters[layout.Z].reshape(layout.Z_shape),
            parameters[layout.variance],
            parameters[layout.lengthscale],
            parameters[layout.noise],
            self._prior,
            fixed=self._fixed,
        )
        gradient = np.empty_like(parameters)
        gradient[layout.Z] = dZ.ravel()
        gradient[layout.variance] = dvariance
        gradient[layout.lengthscale] = dlengthscale
        gradient[layout.noise] = bound.dL_ds2
        return Evaluation(parameters, bound, gradient)

    def evaluate(self, x: np.ndarray) -> Evaluation:
        """The bound, the posterior and d(bound)/d(param_array) at the optimiser's point x [P_free]."""
        return self.evaluate_parameters(self.parameters(x))

    def _to_optimizer_gradient(self, parameters: np.ndarray, gradient: np.ndarray) -> np.ndarray:
        """d/dx of a [P] gradient with respect to the parameters, through the transforms (``gradfactor``).

        ``gradient`` is overwritten: pass a new array.
        """
        for transform, indices in self._transforms:
            gradient[indices] = transform.gradfactor(parameters[indices], gradient[indices])
        return gradient if self._all_free else gradient[self._free]

    def __call__(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """``(-bound, -d bound / dx)`` at x [P_free], as GPy's ``_objective_grads`` returns them.

        A failed evaluation (a matrix not positive definite, ...) returns an infinite objective and the
        last good gradient, clipped, up to the allowed number of failures in a row, as GPy does.
        Floating-point warnings of a trial point (a line search's step to a lengthscale of zero, say)
        are not printed: what they lead to is handled here or by the optimiser.
        """
        self.num_evaluations += 1
        try:
            with np.errstate(all="ignore"):
                evaluation = self.evaluate(x)
        except _FAILURES:
            if self._failures >= self._allowed_failures:
                raise
            self._failures += 1
            if self._last_gradient is None:  # a GPy model evaluated its start when it was built
                self._last_gradient = self.evaluate_parameters(self._start).gradient
            gradient = self._to_optimizer_gradient(self.parameters(x), -self._last_gradient)
            return np.inf, np.clip(gradient, -_GRADIENT_CLIP, _GRADIENT_CLIP)
        self._failures = 0
        self._last_gradient = evaluation.gradient
        self._recent = [(x.copy(), evaluation), *self._recent[:3]]
        return -evaluation.bound.log_marginal, self._to_optimizer_gradient(
            evaluation.parameters, -evaluation.gradient
        )

    def evaluated_at(self, x: np.ndarray) -> Evaluation | None:
        """The evaluation made at exactly x, if it is among the last few, else None."""
        for point, evaluation in self._recent:
            if np.array_equal(point, x):
                return evaluation
        return None


class Optimum(NamedTuple):
    """What :func:`minimize` found: the optimiser's point, the evaluation there and scipy's report."""

    x: np.ndarray  # [P_free]
    evaluation: Evaluation
    info: dict  # fmin_l_bfgs_b's third return value


def minimize(
    objective: LeanObjective,
    x_init: np.ndarray,
    max_iters: int,
    *,
    gtol: float | None = None,
    bfgs_factor: float | None = None,
) -> Optimum:
    """L-BFGS-B on ``objective`` from ``x_init`` [P_free], as GPy's ``lbfgsb`` optimiser calls scipy.

    :param max_iters: the cap on both iterations and evaluations (GPy's ``max_iters``).
    :param gtol: scipy's ``pgtol``; ``bfgs_factor`` its ``factr`` (scipy's defaults when None, as GPy).
    """
    options = {}
    if gtol is not None:
        options["pgtol"] = gtol
    if bfgs_factor is not None:
        options["factr"] = bfgs_factor
    x_opt, _, info = scipy.optimize.fmin_l_bfgs_b(
        objective, x_init, maxfun=max_iters, maxiter=max_iters, **options
    )
    evaluation = objective.evaluated_at(x_opt)
    if evaluation is None:
        evaluation = objective.evaluate(x_opt)
    return Optimum(x_opt, evaluation, info)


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
        optimum = minimize(
            LeanObjective.of_model(self.model),
            x_init,
            self.max_iters,
            gtol=self.gtol,
            bfgs_factor=self.bfgs_factor,
        )
        info = optimum.info
        self.x_opt = optimum.x
        self.f_opt = -optimum.evaluation.bound.log_marginal
        self.funct_eval = info["funcalls"]
        self.status = ("Converged", "Maximum number of f evaluations reached", "Error")[info["warnflag"]]
        if info["warnflag"] == 2:
            self.status = f"Error{info['task']}"
        self.model.expect_evaluation(optimum.evaluation)
