"""``LazyOSGPR``: a streaming sparse GP kept as plain arrays, built as a GPy ``OSGPR`` when asked for.

Building a GPy model (paramz's parameter tree, GPy's constructor, copies of the kernel and the
likelihood, its first evaluation) is about a third of a model's update on the lean path at SOLAR-GP's
sizes. A ``LazyOSGPR`` is, until something asks for the GPy model, only what the model is
made of: its batch ``(X, Y)``, its parameters as GPy's ``param_array`` (inducing inputs, the RBF
kernel's variance and lengthscales, the noise variance), their constraints (paramz's transforms), the
streaming prior and the bound evaluated at the parameters (the posterior). It is updated, optimised
(:class:`~solar_gp.gp.lean.LeanObjective`, the same L-BFGS-B call as GPy's) and predicts from these
arrays; :attr:`LazyOSGPR.model` builds the ``OSGPR`` once, with exactly these parameters and
constraints, and from then on that model is the model (a change made to it is what the next update
starts from).

Every step does what it does to an ``OSGPR`` (:meth:`OSGPR.update <solar_gp.OSGPR.update>`,
:func:`~solar_gp.gp.training.bound_inducing_inputs`, :func:`~solar_gp.gp.training.train`) with the
same arithmetic, so the results are those of the GPy models to the last bit. A model the lean path
does not cover (another kernel, priors, ``lean_path(False)``) is built at once and every step runs on
the GPy model. See docs/training.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from paramz.transformations import Logistic
from paramz.transformations import __fixed__ as FIXED

from ..validation import as_matrix
from .lean import (
    Constraints,
    Evaluation,
    LeanObjective,
    ParameterLayout,
    lean_path_enabled,
    lean_path_unsupported,
    minimize,
)
from .linalg import single_threaded_blas
from .osgpr import OSGPR, checked_batch
from .rbf import RBFParameters, is_plain_rbf
from .streaming import StreamingPrior
from .training import (
    bound_inducing_inputs,
    floor_noise,
    floored_noise_variance,
    is_noise_floored,
    train,
    warn_if_noise_at_ceiling,
)


@dataclass
class _Arrays:
    """A model not built yet: everything its GPy model would be built from."""

    X: np.ndarray  # [N, d] checked, owned
    Y: np.ndarray  # [N, R]
    parameters: np.ndarray  # [P] GPy's param_array
    layout: ParameterLayout
    prior: StreamingPrior | None
    kernel: object  # a GPy.kern.RBF carrying the kernel's constraints; shared, never modified
    likelihood: object  # a GPy.likelihoods.Gaussian carrying the noise's constraints; likewise
    name: str
    Z_bounds: tuple[np.ndarray, np.ndarray] | None = None  # [d] each, from bound_inducing_inputs
    evaluation: Evaluation | None = None  # the bound at ``parameters``, once evaluated


class LazyOSGPR:
    """An :class:`~solar_gp.OSGPR` held as plain arrays until its GPy model is asked for (:attr:`model`).

    Made from a GPy model (``LazyOSGPR(model)``, built already) and by :meth:`update` and
    :meth:`successor` (the next models, not built). :meth:`bound_inducing_inputs` and :meth:`train`
    prepare and optimise a new model in place, as they would an ``OSGPR``; prediction, the posterior
    and the streaming prior need no GPy model.

    :param model: the GPy model.
    """

    def __init__(self, model: OSGPR):
        if not isinstance(model, OSGPR):
            raise ValueError(f"model must be an OSGPR, got {type(model).__name__}")
        self._model: OSGPR | None = model
        self._arrays: _Arrays | None = None

    @classmethod
    def _deferred(cls, arrays: _Arrays) -> LazyOSGPR:
        lazy = cls.__new__(cls)
        lazy._model, lazy._arrays = None, arrays
        return lazy

    # ------------------------------------------------------------------ the GPy model

    @property
    def is_built(self) -> bool:
        """Whether the GPy model exists (then it, not the arrays, is the model)."""
        return self._model is not None

    @property
    def model(self) -> OSGPR:
        """The GPy model, built on first access with this model's parameters, constraints and prior."""
        if self._model is None:
            a = self._arrays
            kernel, likelihood = a.kernel.copy(), a.likelihood.copy()
            kernel[:] = a.parameters[a.layout.variance : a.layout.noise]
            likelihood[:] = a.parameters[a.layout.noise : a.layout.noise + 1]
            Z = a.parameters[a.layout.Z].reshape(a.layout.Z_shape)
            with single_threaded_blas():
                model = OSGPR(a.X, a.Y, kernel, Z, prior=a.prior, likelihood=likelihood, name=a.name)
                if a.Z_bounds is not None:
                    bound_inducing_inputs(model, *a.Z_bounds)
            self._model, self._arrays = model, None
        return self._model

    # ------------------------------------------------------------------ what the model is

    @property
    def name(self) -> str:
        """The GPy model's name."""
        return self._model.name if self.is_built else self._arrays.name

    @name.setter
    def name(self, value: str) -> None:
        if self.is_built:
            self._model.name = value
        else:
            self._arrays.name = value

    @property
    def Z(self) -> np.ndarray:
        """[M, d] the inducing inputs (a read-only view of the parameters until built)."""
        if self.is_built:
            return self._model.Z.values
        Z = self._arrays.parameters[self._arrays.layout.Z].reshape(self._arrays.layout.Z_shape)
        Z.flags.writeable = False
        return Z

    @property
    def input_dim(self) -> int:
        """d."""
        return self._model.input_dim if self.is_built else self._arrays.X.shape[1]

    @property
    def output_dim(self) -> int:
        """R."""
        return self._model.output_dim if self.is_built else self._arrays.Y.shape[1]

    @property
    def num_hyperparameters(self) -> int:
        """The kernel's and the likelihood's parameters together (``kern.size + likelihood.size``)."""
        if self.is_built:
            return self._model.kern.size + self._model.likelihood.size
        return self._arrays.layout.size - self._arrays.layout.Z.stop

    @property
    def noise_variance(self) -> float:
        """The Gaussian noise variance."""
        if self.is_built:
            return self._model.likelihood.variance.item()
        return float(self._arrays.parameters[self._arrays.layout.noise])

    @property
    def rbf(self) -> RBFParameters | None:
        """The kernel's values when it is a plain ``GPy.kern.RBF`` (always so until built), else None."""
        if self.is_built:
            kern = self._model.kern
            if not is_plain_rbf(kern, self._model.input_dim):
                return None
            return RBFParameters(kern.variance.item(), np.array(kern.lengthscale.values))
        parameters, layout = self._arrays.parameters, self._arrays.layout
        return RBFParameters(float(parameters[layout.variance]), parameters[layout.lengthscale].copy())

    @property
    def signal_variance(self) -> float:
        """The prior variance of f: the RBF kernel's variance, or (another kernel) the mean of its
        diagonal at the inducing inputs."""
        rbf = self.rbf
        if rbf is not None:
            return rbf.variance
        return float(np.mean(self._model.kern.Kdiag(self._model.Z.values)))

    @property
    def posterior(self):
        """The posterior at the current parameters (a :class:`~solar_gp.gp.inference.StreamingPosterior`)."""
        if self.is_built:
            return self._model.posterior
        a = self._arrays
        if a.evaluation is None:
            a.evaluation = self._objective().evaluate_parameters(a.parameters)
        return a.evaluation.bound.posterior

    def streaming_prior(self) -> StreamingPrior:
        """The posterior over f(Z) under the current hyperparameters, frozen, for the next batch."""
        if self.is_built:
            return self._model.streaming_prior()
        return self.posterior.streaming_prior(self.Z)

    def predict(self, X, include_likelihood: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(mean [N, R], var [N, 1])`` at X [N, d], as ``OSGPR.predict`` gives them.

        GPy's prediction from the posterior, with a plain RBF kernel evaluated in numpy on the lean
        path, built or not (so building the model changes no prediction).

        :param include_likelihood: whether ``var`` includes the noise variance (GPy's argument), or is
            the variance of f alone.
        """
        rbf = self.rbf
        if rbf is None or not lean_path_enabled():
            return self.model.predict(X, include_likelihood=include_likelihood)
        X = as_matrix(X, "Xnew", columns=self.input_dim)
        mean, var = self.posterior._raw_predict(rbf, X, self.Z)
        return mean, var + self.noise_variance if include_likelihood else var

    # ------------------------------------------------------------------ the next models

    def update(self, X, Y, Z=None) -> LazyOSGPR:
        """The next model, for a new batch, seeded with this model's posterior (not yet optimised).

        As :meth:`OSGPR.update <solar_gp.OSGPR.update>`: this model's kernel and noise parameters and
        their constraints; inducing inputs Z [M', d] (this model's by default), free.
        """
        return self.successor(X, Y, self.Z if Z is None else Z, prior=self.streaming_prior(), name=self.name)

    def successor(
        self,
        X,
        Y,
        Z,
        *,
        prior: StreamingPrior | None,
        name: str = "osgpr",
        noise_variance: float | None = None,
    ) -> LazyOSGPR:
        """A new model of this one's kernel and noise parameters (and constraints), not yet optimised.

        Built at once (as ``OSGPR(X, Y, kern.copy(), Z, prior=prior, likelihood=likelihood.copy())``)
        when the lean path does not cover it.

        :param X: [N, d] its batch; ``Y`` [N, R].
        :param Z: [M', d] its inducing inputs (free).
        :param prior: its streaming prior; None for a first-batch bound.
        :param name: the GPy model's name.
        :param noise_variance: its starting noise variance; this model's when None.
        """
        if self.is_built:
            model = self._model
            if lean_path_unsupported(model) is not None:
                likelihood = model.likelihood.copy()
                if noise_variance is not None:
                    likelihood.variance = noise_variance
                return LazyOSGPR(
                    OSGPR(X, Y, model.kern.copy(), Z, prior=prior, likelihood=likelihood, name=name)
                )
            kernel, likelihood = model.kern.copy(), model.likelihood.copy()  # kept unmodified from here
            values = model.param_array[model.Z.size :]
        else:
            a = self._arrays
            kernel, likelihood, values = a.kernel, a.likelihood, a.parameters[a.layout.variance :]
        if noise_variance is not None:
            values = np.concatenate([values[:-1], [float(noise_variance)]])  # the noise variance is last
        X, Y, Z = checked_batch(X, Y, self.input_dim, Z, prior)
        layout = ParameterLayout(Z.shape, values.size - 2)
        arrays = _Arrays(X, Y, np.concatenate([Z.ravel(), values]), layout, prior, kernel, likelihood, name)
        successor = LazyOSGPR._deferred(arrays)
        if not lean_path_enabled():  # GPy's path throughout: built now, as OSGPR.update builds it
            return LazyOSGPR(successor.model)
        return successor

    # ------------------------------------------------------------------ preparing and optimising

    def bound_inducing_inputs(self, low: np.ndarray, high: np.ndarray) -> None:
        """Clip the inducing inputs into the box from ``low`` to ``high`` ([d] each) and bound them there.

        As :func:`solar_gp.gp.training.bound_inducing_inputs` does to a GPy model: each column of Z
        gets paramz's logistic transform onto ``[low_j, high_j]``. In place.
        """
        if self.is_built:
            bound_inducing_inputs(self._model, low, high)
            return
        a = self._arrays
        a.parameters[a.layout.Z] = np.clip(self.Z, low, high).ravel()
        a.Z_bounds = (np.array(low, dtype=float), np.array(high, dtype=float))
        a.evaluation = None

    def train(self, max_iters: int, *, hold: bool = False) -> None:
        """Optimise the model (at most ``max_iters`` iterations; none at 0) with its noise floored.

        As :func:`solar_gp.gp.training.train` does to the GPy model: the same floor, bound, transforms
        and L-BFGS-B call, so the same optimum. If the bound cannot be evaluated the exception
        propagates (as the GPy model's constructor raises it) and the model keeps its parameters.

        :param hold: keep the kernel's and the noise's parameters as they are, optimising the inducing
            inputs only: each of them without a fixed entry is fixed while the model trains and freed
            after (one a caller fixed stays so; a noise variance held or fixed is not floored).
        """
        if self.is_built:
            model = self._model
            held = [
                parameter
                for part in (model.kern, model.likelihood)
                for parameter in (part.flattened_parameters if hold else ())
                if not parameter._has_fixes()
            ]
            for parameter in held:
                parameter.fix(warning=False)
            try:
                train(model, max_iters)
            finally:
                for parameter in held:
                    parameter.unfix()
            return
        a = self._arrays
        noise = a.layout.noise
        parameters = a.parameters.copy()
        likelihood = a.likelihood
        extra = ()
        fixed = self._fixed_indices()
        if hold:
            layout = a.layout
            leaves = [
                np.array([layout.variance]),
                np.arange(layout.size)[layout.lengthscale],
                np.array([noise]),
            ]
            extra = tuple((FIXED, leaf) for leaf in leaves if not np.isin(leaf, fixed).any())
        noise_held = any(noise in indices for _, indices in extra) or noise in fixed
        if not noise_held:
            parameters[noise] = floored_noise_variance(parameters[noise])
            if not is_noise_floored(likelihood):
                likelihood = likelihood.copy()
                likelihood[:] = parameters[noise : noise + 1]
                floor_noise(likelihood)
                parameters[noise] = likelihood.variance.item()
        objective = self._objective(parameters, likelihood, extra)
        if max_iters > 0 and objective.num_free > 0:
            with single_threaded_blas():
                evaluation = minimize(objective, objective.start, max_iters).evaluation
        else:
            evaluation = objective.evaluate_parameters(parameters)
        a.parameters, a.likelihood, a.evaluation = evaluation.parameters, likelihood, evaluation
        if max_iters > 0 and not noise_held and is_noise_floored(likelihood):
            warn_if_noise_at_ceiling(float(a.parameters[noise]), a.name)

    def _fixed_indices(self) -> np.ndarray:
        """The entries of the parameters fixed by the kernel's and the likelihood's own constraints."""
        a = self._arrays
        fixed = [
            indices + offset
            for part, offset in ((a.kernel, a.layout.variance), (a.likelihood, a.layout.noise))
            for transform, indices in part.constraints.items()
            if transform is FIXED
        ]
        return np.concatenate(fixed) if fixed else np.zeros(0, dtype=int)

    def _objective(
        self, parameters: np.ndarray | None = None, likelihood=None, extra: Constraints = ()
    ) -> LeanObjective:
        """The bound as a function of the optimiser's point, from ``parameters`` (the current ones).

        :param extra: constraints added to the model's for this objective (a hold's ``__fixed__``).
        """
        a = self._arrays
        return LeanObjective(
            a.X,
            a.Y,
            a.prior,
            a.parameters if parameters is None else parameters,
            a.layout,
            self._constraints(a.likelihood if likelihood is None else likelihood) + tuple(extra),
            allowed_failures=OSGPR._allowed_failures,
        )

    def _constraints(self, likelihood) -> Constraints:
        """paramz's constraints of the parameters: the kernel's, the noise's and the inducing bounds."""
        a = self._arrays
        constraints = [
            (transform, indices + offset)
            for part, offset in ((a.kernel, a.layout.variance), (likelihood, a.layout.noise))
            for transform, indices in part.constraints.items()
        ]
        if a.Z_bounds is not None:
            M, d = a.layout.Z_shape
            for j, (low, high) in enumerate(zip(*a.Z_bounds)):
                constraints.append((Logistic(low, high), j + d * np.arange(M)))
        return tuple(constraints)
