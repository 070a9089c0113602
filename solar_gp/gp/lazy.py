"""``LazyOSGPR``: a streaming sparse GP kept as plain arrays, built as a GPy ``OSGPR`` when asked for.

Building a GPy model (paramz's parameter tree, GPy's constructor, copies of the kernel and the
likelihood, its first evaluation) costs more than optimising it on the lean path at SOLAR-GP's sizes.
A ``LazyOSGPR`` is, until something asks for the GPy model, only what the model is made of: its batch
``(X, Y)``, its parameters as GPy's ``param_array`` (inducing inputs, the RBF kernel's variance and
lengthscales, the noise variance), their constraints (paramz's transforms), the streaming prior and the
bound evaluated at the parameters (the posterior). It is updated, optimised (with
:class:`~solar_gp.gp.lean.LeanObjective` and the same L-BFGS-B call as GPy's) and predicts from these
arrays; :attr:`LazyOSGPR.model` builds the ``OSGPR`` once, with exactly these parameters and
constraints, and from then on that model is the truth (a change made to it is what the next update
starts from).

A model the lean path does not cover (another kernel, priors, ``lean_path(False)``) is built at once,
and every step then runs on the GPy model, as ``OSGPR`` alone does. See docs/training.md.
"""

from __future__ import annotations

import numpy as np
from paramz.transformations import Logistic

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
from .training import bound_inducing_inputs, floor_noise, floored_noise_variance, is_noise_floored, train


class LazyOSGPR:
    """An :class:`~solar_gp.OSGPR` held as plain arrays until its GPy model is asked for (:attr:`model`).

    Made by :meth:`from_model` (a GPy model, already built) and by :meth:`update` and
    :meth:`successor` (the next models). :meth:`bound_inducing_inputs` and :meth:`train` prepare and
    optimise a new model in place, as they would an ``OSGPR``; prediction, the posterior and the
    streaming prior need no GPy model.
    """

    def __init__(
        self,
        X: np.ndarray,
        Y: np.ndarray,
        parameters: np.ndarray,
        layout: ParameterLayout,
        prior: StreamingPrior | None,
        kernel,
        likelihood,
        name: str,
    ):
        """A model not built yet (use :meth:`from_model`, :meth:`update` or :meth:`successor`).

        :param X: [N, d] checked batch inputs; ``Y`` [N, R] its outputs (kept, not copied).
        :param parameters: [P] GPy's ``param_array`` of the model (kept, not copied).
        :param layout: where Z, the kernel's and the noise's parameters sit in ``parameters``.
        :param prior: the old posterior, or None.
        :param kernel: a ``GPy.kern.RBF`` whose constraints the model's kernel has (never modified).
        :param likelihood: a ``GPy.likelihoods.Gaussian``, likewise, for the noise variance.
        :param name: the GPy model's name.
        """
        self._model: OSGPR | None = None
        self._X, self._Y, self._parameters, self._layout = X, Y, parameters, layout
        self._prior, self._kernel, self._likelihood, self._name = prior, kernel, likelihood, name
        self._Z_bounds: tuple[np.ndarray, np.ndarray] | None = None
        self._evaluation: Evaluation | None = None

    @classmethod
    def from_model(cls, model: OSGPR) -> LazyOSGPR:
        """A built model: every step runs on ``model``, and its successors start from it."""
        lazy = cls.__new__(cls)
        lazy._model = model
        return lazy

    # ------------------------------------------------------------------ the GPy model

    @property
    def is_built(self) -> bool:
        """Whether the GPy model exists (then it, not the arrays, holds the model)."""
        return self._model is not None

    @property
    def model(self) -> OSGPR:
        """The GPy model, built on first access with this model's parameters, constraints and prior."""
        if self._model is None:
            layout, parameters = self._layout, self._parameters
            kernel, likelihood = self._kernel.copy(), self._likelihood.copy()
            kernel[:] = parameters[layout.variance : layout.noise]
            likelihood[:] = parameters[layout.noise : layout.noise + 1]
            Z = parameters[layout.Z].reshape(layout.Z_shape)
            with single_threaded_blas():
                model = OSGPR(
                    self._X, self._Y, kernel, Z, prior=self._prior, likelihood=likelihood, name=self._name
                )
                if self._Z_bounds is not None:
                    bound_inducing_inputs(model, *self._Z_bounds)
            self._model = model
        return self._model

    # ------------------------------------------------------------------ what the model is

    @property
    def name(self) -> str:
        """The GPy model's name."""
        return self._model.name if self.is_built else self._name

    @name.setter
    def name(self, value: str) -> None:
        if self.is_built:
            self._model.name = value
        else:
            self._name = value

    @property
    def Z(self) -> np.ndarray:
        """[M, d] the inducing inputs."""
        if self.is_built:
            return self._model.Z.values
        return self._parameters[self._layout.Z].reshape(self._layout.Z_shape)

    @property
    def input_dim(self) -> int:
        """d."""
        return self._model.input_dim if self.is_built else self._X.shape[1]

    @property
    def output_dim(self) -> int:
        """R."""
        return self._model.output_dim if self.is_built else self._Y.shape[1]

    @property
    def noise_variance(self) -> float:
        """The Gaussian noise variance."""
        if self.is_built:
            return self._model.likelihood.variance.item()
        return float(self._parameters[self._layout.noise])

    @property
    def rbf(self) -> RBFParameters | None:
        """The kernel's values when it is a plain ``GPy.kern.RBF`` (always so until built), else None."""
        if self.is_built:
            kern = self._model.kern
            if not is_plain_rbf(kern, self._model.input_dim):
                return None
            return RBFParameters(kern.variance.item(), np.array(kern.lengthscale.values))
        layout = self._layout
        return RBFParameters(float(self._parameters[layout.variance]), self._parameters[layout.lengthscale])

    @property
    def posterior(self):
        """The posterior at the current parameters (a :class:`~solar_gp.gp.inference.StreamingPosterior`)."""
        if self.is_built:
            return self._model.posterior
        if self._evaluation is None:
            self._evaluation = self._objective().evaluate_parameters(self._parameters)
        return self._evaluation.result[0]

    def streaming_prior(self) -> StreamingPrior:
        """The posterior over f(Z) under the current hyperparameters, frozen, for the next batch."""
        if self.is_built:
            return self._model.streaming_prior()
        return self.posterior.streaming_prior(self.Z)

    def predict(self, X) -> tuple[np.ndarray, np.ndarray]:
        """``(mean [N, R], var [N, 1])`` at X [N, d], noise included, as ``OSGPR.predict`` gives them.

        GPy's prediction from the posterior, with a plain RBF kernel evaluated in numpy on the lean path
        (built or not, so that building the model changes no prediction).
        """
        rbf = self.rbf
        if rbf is None or not lean_path_enabled():
            return self.model.predict(X)
        X = as_matrix(X, "Xnew", columns=self.input_dim)
        mean, var = self.posterior._raw_predict(rbf, X, self.Z)
        return mean, var + self.noise_variance

    # ------------------------------------------------------------------ the next models

    def update(self, X, Y, Z=None) -> LazyOSGPR:
        """The next model, for a new batch, seeded with this model's posterior (not yet optimised).

        As :meth:`OSGPR.update <solar_gp.OSGPR.update>`: this model's kernel and noise parameters and
        their constraints; inducing inputs Z [M', d] (this model's by default), free.
        """
        return self.successor(
            X, Y, self.Z if Z is None else Z, prior=self.streaming_prior(), name=self.name
        )

    def successor(self, X, Y, Z, *, prior: StreamingPrior | None, name: str = "osgpr") -> LazyOSGPR:
        """A new model of this one's kernel and noise parameters (and constraints), not yet optimised.

        :param X: [N, d] its batch; ``Y`` [N, R].
        :param Z: [M', d] its inducing inputs (free).
        :param prior: its streaming prior; None for a first-batch bound.
        :param name: the GPy model's name.
        """
        if self.is_built:
            kernel, likelihood = self._model.kern, self._model.likelihood
            if lean_path_unsupported(self._model) is not None:
                return LazyOSGPR.from_model(
                    OSGPR(X, Y, kernel.copy(), Z, prior=prior, likelihood=likelihood.copy(), name=name)
                )
            kernel, likelihood = kernel.copy(), likelihood.copy()  # the templates: never modified
            values = self._model.param_array[self._model.Z.size :]
        elif not lean_path_enabled():
            return LazyOSGPR.from_model(self.model).successor(X, Y, Z, prior=prior, name=name)
        else:
            kernel, likelihood = self._kernel, self._likelihood
            values = self._parameters[self._layout.variance :]
        X, Y, Z = checked_batch(X, Y, self.input_dim, Z, prior)
        layout = ParameterLayout(Z.shape, values.size - 2)
        return LazyOSGPR(X, Y, np.concatenate([Z.ravel(), values]), layout, prior, kernel, likelihood, name)

    # ------------------------------------------------------------------ preparing and optimising

    def bound_inducing_inputs(self, low: np.ndarray, high: np.ndarray) -> None:
        """Clip the inducing inputs into the box [low, high] [d] and bound them there (in place).

        As :func:`solar_gp.gp.training.bound_inducing_inputs` does to a GPy model: each column of Z
        gets paramz's logistic transform onto ``[low_j, high_j]``.
        """
        if self.is_built:
            bound_inducing_inputs(self._model, low, high)
            return
        Z = np.clip(self.Z, low, high)
        self._parameters[self._layout.Z] = Z.ravel()
        self._Z_bounds = (np.array(low, dtype=float), np.array(high, dtype=float))
        self._evaluation = None

    def train(self, max_iters: int) -> None:
        """Optimise the model (at most ``max_iters`` iterations; none at 0) with its noise floored.

        As :func:`solar_gp.gp.training.train` does to the GPy model: the same bound, transforms and
        L-BFGS-B call, so the same optimum. If the bound cannot be evaluated the exception propagates
        (as the GPy model's constructor raises it).
        """
        if self.is_built:
            train(self._model, max_iters)
            return
        noise = self._layout.noise
        self._parameters[noise] = floored_noise_variance(self._parameters[noise])
        if not is_noise_floored(self._likelihood):
            self._likelihood = self._likelihood.copy()
            self._likelihood[:] = self._parameters[noise : noise + 1]
            floor_noise(self._likelihood)
            self._parameters[noise] = self._likelihood.variance.item()
        objective = self._objective()
        if max_iters > 0 and objective.num_free > 0:
            with single_threaded_blas():
                optimum = minimize(objective, objective.start, max_iters)
            self._parameters, self._evaluation = optimum.evaluation.parameters, optimum.evaluation
        else:
            self._evaluation = objective.evaluate_parameters(self._parameters)

    def _objective(self) -> LeanObjective:
        """The bound as a function of the optimiser's point, from the current parameters."""
        return LeanObjective(
            self._X,
            self._Y,
            self._prior,
            self._parameters,
            self._layout,
            self._constraints(),
            allowed_failures=OSGPR._allowed_failures,
        )

    def _constraints(self) -> Constraints:
        """paramz's constraints of the parameters: the kernel's, the noise's and the inducing bounds."""
        layout = self._layout
        constraints = [
            (transform, indices + offset)
            for part, offset in ((self._kernel, layout.variance), (self._likelihood, layout.noise))
            for transform, indices in part.constraints.items()
        ]
        if self._Z_bounds is not None:
            M, d = layout.Z_shape
            for j, (low, high) in enumerate(zip(*self._Z_bounds)):
                constraints.append((Logistic(low, high), j + d * np.arange(M)))
        return tuple(constraints)
