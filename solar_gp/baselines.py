"""The regressors a user would pick instead of SOLAR-GP, behind the same streaming interface.

Every baseline is driven exactly as :class:`solar_gp.SolarGP` is, so the teleoperation loop runs any
of them unchanged::

    model.initialize(X, Y)          # first batch, X: [N, d], Y: [N, R]; optimises hyperparameters
    model.update(X, Y)              # a new batch of pairs (it may be small: 5-20 pairs)
    mean, var = model.predict(Xs)   # each [N*, R]; var is the predictive variance of y (noise included)
    model.num_models                # 1, or the number of local models of LocalGPR

- :class:`StreamingSparseGP`: one OSGPR chain (Bui et al. 2017), SOLAR-GP's Fig. 5(c) baseline.
- :class:`BatchSGPR`: Titsias' SGPR retrained from scratch on all data so far.
- :class:`ExactGP`: an exact GP on the most recent ``max_points`` pairs, hyperparameters warm-started.
- :class:`LocalGPR`: local GP regression (Nguyen-Tuong, Peters & Seeger 2009), capped local exact GPs.

Bad input raises :class:`ValueError` naming the argument; ``update`` or ``predict`` before
``initialize`` raises :class:`NotInitializedError` (a ``RuntimeError``, as SolarGP raises, and a
``ValueError``). An update is all-or-nothing: the next state is built completely (validated data, new
GPy models, advanced random generator) before it replaces the current one, so an update that raises,
in validation or in training, leaves the model as it was.
"""

from __future__ import annotations

import copy
import logging
from dataclasses import dataclass, replace

import GPy
import numpy as np

from solar_gp.gp import linalg
from solar_gp.gp.osgpr import OSGPR
from solar_gp.gp.training import train
from solar_gp.local.inducing import next_inducing_inputs
from solar_gp.local.mixture import combine, mixture_weights
from solar_gp.local.partition import log_proximity
from solar_gp.validation import as_count, as_matrix, as_real, matching_rows

logger = logging.getLogger(__name__)

__all__ = ["BatchSGPR", "ExactGP", "LocalGPR", "NotInitializedError", "StreamingSparseGP"]


class NotInitializedError(RuntimeError, ValueError):
    """``update`` or ``predict`` was called before ``initialize`` (catchable as either base class)."""


def _as_pairs(X, Y, input_dim: int | None = None, output_dim: int | None = None):
    """Validated copies (the GPy models keep them) of a batch of pairs X: [N, d], Y: [N, R]."""
    X = as_matrix(X, "X", columns=input_dim).copy()
    Y = as_matrix(Y, "Y", columns=output_dim).copy()
    matching_rows(X, Y)
    return X, Y


def _random_rows(X: np.ndarray, num_rows: int, rng: np.random.Generator) -> np.ndarray:
    """A copy of ``min(num_rows, N)`` distinct rows of X: [N, d], drawn at random."""
    return X[rng.permutation(X.shape[0])[:num_rows]].copy()


class _StreamingRegressor:
    """The shared streaming interface: validation, the not-initialised guard, all-or-nothing updates.

    A subclass builds a state (its GPy model, or everything it predicts from) in ``_first_state`` and
    ``_next_state`` and predicts from ``self._state`` in ``_predict``. Builders never mutate the current
    state; they receive a copy of the random generator, which replaces the current one on success only.
    They run with BLAS and OpenMP on one thread, as OSGPR optimises: the matrices are small (see
    :func:`solar_gp.gp.linalg.single_threaded_blas`).

    :param kernel: GPy kernel used as a template (copied, never mutated); None for
        ``GPy.kern.RBF(d, ARD=True)``.
    :param max_iters: optimiser iterations per fit (0 keeps the hyperparameters as they are).
    :param noise_variance: initial Gaussian noise variance of the first fit (SolarGP's default).
    :param seed: seed of the random choices (inducing inputs, subsamples).
    """

    def __init__(
        self,
        *,
        kernel: GPy.kern.Kern | None,
        max_iters: int,
        noise_variance: float,
        seed: int | None = None,
    ):
        if kernel is not None and not isinstance(kernel, GPy.kern.Kern):
            raise TypeError(f"kernel must be a GPy kernel or None, got {type(kernel).__name__}")
        if not as_real(noise_variance, "noise_variance") > 0.0:
            raise ValueError(f"noise_variance must be positive, got {noise_variance!r}")
        self.max_iters = as_count(max_iters, "max_iters", minimum=0)
        self.noise_variance = float(noise_variance)
        self._kernel_template = kernel
        self._rng = np.random.default_rng(seed)
        self._state = None
        self._input_dim: int | None = None
        self._output_dim: int | None = None

    @property
    def is_initialized(self) -> bool:
        """Whether ``initialize`` has succeeded."""
        return self._state is not None

    @property
    def num_models(self) -> int:
        """The number of GP models behind the predictions."""
        return 1

    @property
    def input_dim(self) -> int | None:
        """d, the number of input columns (None before ``initialize``)."""
        return self._input_dim

    @property
    def output_dim(self) -> int | None:
        """R, the number of output columns (None before ``initialize``)."""
        return self._output_dim

    def initialize(self, X, Y, *, reset: bool = False) -> None:
        """Fit the first batch.

        :param X: [N, d] inputs.
        :param Y: [N, R] outputs.
        :param reset: allow re-initialising a trained model, which discards everything it learned.
        :raises ValueError: if the model is already initialised and ``reset`` is False.
        """
        if self.is_initialized and not reset:
            raise ValueError("the model is already initialised: pass reset=True to discard what it learned")
        X, Y = _as_pairs(X, Y)
        if self._kernel_template is not None and self._kernel_template.input_dim != X.shape[1]:
            raise ValueError(f"kernel has input_dim {self._kernel_template.input_dim}, X has {X.shape[1]}")
        rng = copy.deepcopy(self._rng)
        with linalg.single_threaded_blas():
            state = self._first_state(X, Y, self._new_kernel(X.shape[1]), rng)
        self._state, self._rng = state, rng
        self._input_dim, self._output_dim = X.shape[1], Y.shape[1]

    def update(self, X, Y) -> None:
        """Train on a new batch of pairs.

        :param X: [N, d] inputs, d as at initialize.
        :param Y: [N, R] outputs, R as at initialize.
        """
        self._require_initialized("update")
        X, Y = _as_pairs(X, Y, self._input_dim, self._output_dim)
        rng = copy.deepcopy(self._rng)
        with linalg.single_threaded_blas():
            state = self._next_state(X, Y, rng)
        self._state, self._rng = state, rng

    def predict(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Predictive mean and variance of y at X: [N, d]; each returned array is [N, R]."""
        self._require_initialized("predict")
        mean, var = self._predict(as_matrix(X, "X", columns=self._input_dim))
        return mean, np.broadcast_to(var, mean.shape).copy()

    def _require_initialized(self, method: str) -> None:
        if self._state is None:
            raise NotInitializedError(f"{type(self).__name__}.{method} called before initialize")

    def _new_kernel(self, input_dim: int) -> GPy.kern.Kern:
        if self._kernel_template is None:
            return GPy.kern.RBF(input_dim, ARD=True)
        return self._kernel_template.copy()

    def _first_state(self, X, Y, kernel, rng):
        raise NotImplementedError

    def _next_state(self, X, Y, rng):
        raise NotImplementedError

    def _predict(self, X):
        raise NotImplementedError


class _SingleModel(_StreamingRegressor):
    """A baseline whose state is one GPy model, predicting with its ``predict``."""

    @property
    def model(self) -> GPy.core.GP:
        """The current GPy model (inspect it; changing it changes the predictions)."""
        self._require_initialized("model")
        return self._state

    def _predict(self, X):
        return self._state.predict(X)


class StreamingSparseGP(_SingleModel):
    """One streaming sparse GP chain (OSGPR, Bui et al. 2017): SOLAR-GP's Fig. 5(c) baseline.

    The first batch is fitted with ``num_inducing`` inducing inputs drawn at random from it (all of
    it if smaller); each update builds the next OSGPR from the current one's posterior and optimises it
    on the new batch only, so its cost does not grow with the data seen. The update's inducing inputs
    start from the previous ones, topped up to ``num_inducing`` with new inputs if the first batch was
    smaller, with a fraction ``inducing_refresh`` of them (of the previous ones, as far as the
    batch allows) replaced by random new inputs (SOLAR-GP §III-3: new data among the initial support
    points biases the model towards it).

    :param num_inducing: M, the number of inducing inputs.
    :param kernel: GPy kernel template; None for ``GPy.kern.RBF(d, ARD=True)``.
    :param max_iters: optimiser iterations per fit.
    :param inducing_refresh: fraction of the inducing inputs replaced by new inputs at each update (as
        :class:`solar_gp.SolarGP`'s setting of the same name).
    :param noise_variance: initial Gaussian noise variance.
    :param seed: seed of the random choice of inducing inputs.
    """

    def __init__(
        self,
        num_inducing: int = 25,
        *,
        kernel: GPy.kern.Kern | None = None,
        max_iters: int = 200,
        inducing_refresh: float = 0.0,
        noise_variance: float = 1e-2,
        seed: int | None = 0,
    ):
        super().__init__(kernel=kernel, max_iters=max_iters, noise_variance=noise_variance, seed=seed)
        self.num_inducing = as_count(num_inducing, "num_inducing")
        if not 0.0 <= as_real(inducing_refresh, "inducing_refresh") <= 1.0:
            raise ValueError(f"inducing_refresh must lie in [0, 1], got {inducing_refresh!r}")
        self.inducing_refresh = float(inducing_refresh)

    def _first_state(self, X, Y, kernel, rng):
        likelihood = GPy.likelihoods.Gaussian(variance=self.noise_variance)
        model = OSGPR(X, Y, kernel, _random_rows(X, self.num_inducing, rng), likelihood=likelihood)
        train(model, self.max_iters)
        return model

    def _next_state(self, X, Y, rng):
        Z = next_inducing_inputs(self._state.Z.values, X, self.num_inducing, self.inducing_refresh, rng)
        model = self._state.update(X, Y, Z=Z)
        train(model, self.max_iters)
        return model


class BatchSGPR(_SingleModel):
    """Titsias' sparse GP (``GPy.models.SparseGPRegression``) retrained from scratch on all data so far.

    Every update appends the batch to the data, draws ``num_inducing`` inducing inputs at random from
    all of it and optimises a fresh model from the kernel template: accurate, but each update costs
    O(N M^2) per optimiser step in the N pairs seen so far.

    :param num_inducing: M, the number of inducing inputs (all the data while N < M).
    :param kernel: GPy kernel template; None for ``GPy.kern.RBF(d, ARD=True)``.
    :param max_iters: optimiser iterations per fit.
    :param noise_variance: initial Gaussian noise variance of every fit.
    :param seed: seed of the random choice of inducing inputs.
    """

    def __init__(
        self,
        num_inducing: int = 25,
        *,
        kernel: GPy.kern.Kern | None = None,
        max_iters: int = 200,
        noise_variance: float = 1e-2,
        seed: int | None = 0,
    ):
        super().__init__(kernel=kernel, max_iters=max_iters, noise_variance=noise_variance, seed=seed)
        self.num_inducing = as_count(num_inducing, "num_inducing")

    @property
    def num_data(self) -> int:
        """N, the number of pairs trained on so far."""
        return 0 if self._state is None else self._state.num_data

    def _first_state(self, X, Y, kernel, rng):
        Z = _random_rows(X, self.num_inducing, rng)
        model = GPy.models.SparseGPRegression(X, Y, kernel=kernel, Z=Z)
        model.likelihood.variance = self.noise_variance
        train(model, self.max_iters)
        return model

    def _next_state(self, X, Y, rng):
        X_all = np.vstack([np.asarray(self._state.X), X])
        Y_all = np.vstack([np.asarray(self._state.Y), Y])
        return self._first_state(X_all, Y_all, self._new_kernel(self._input_dim), rng)


class ExactGP(_SingleModel):
    """An exact GP (``GPy.models.GPRegression``) on the most recent ``max_points`` pairs.

    Cap policy: a sliding window; once more than ``max_points`` pairs have been seen, the oldest are
    dropped, so the model tracks the recent part of the stream and forgets the rest. Each update
    re-optimises from the previous fit's kernel and noise hyperparameters (warm start).

    :param max_points: the cap on the number of pairs held.
    :param kernel: GPy kernel template; None for ``GPy.kern.RBF(d, ARD=True)``.
    :param max_iters: optimiser iterations per fit.
    :param noise_variance: initial Gaussian noise variance of the first fit.
    """

    def __init__(
        self,
        *,
        max_points: int = 1000,
        kernel: GPy.kern.Kern | None = None,
        max_iters: int = 200,
        noise_variance: float = 1e-2,
    ):
        super().__init__(kernel=kernel, max_iters=max_iters, noise_variance=noise_variance)
        self.max_points = as_count(max_points, "max_points")

    @property
    def num_data(self) -> int:
        """The number of pairs held (at most ``max_points``)."""
        return 0 if self._state is None else self._state.num_data

    def _first_state(self, X, Y, kernel, rng):
        return self._fit(X, Y, kernel, self.noise_variance)

    def _next_state(self, X, Y, rng):
        previous = self._state
        X_all = np.vstack([np.asarray(previous.X), X])
        Y_all = np.vstack([np.asarray(previous.Y), Y])
        return self._fit(X_all, Y_all, previous.kern.copy(), previous.likelihood.variance.item())

    def _fit(self, X, Y, kernel, noise_variance: float) -> GPy.models.GPRegression:
        model = GPy.models.GPRegression(
            X[-self.max_points :], Y[-self.max_points :], kernel=kernel, noise_var=noise_variance
        )
        train(model, self.max_iters)
        return model


@dataclass(frozen=True, eq=False)
class _LocalModel:
    """One local exact GP: its data (at most the cap), its center and the GPy model fitted to it."""

    X: np.ndarray  # [n, d]
    Y: np.ndarray  # [n, R]
    center: np.ndarray  # [d], the mean of X
    gp: GPy.models.GPRegression


@dataclass(frozen=True, eq=False)
class _LocalState:
    """Everything LocalGPR predicts from: the shared hyperparameters and the local models."""

    kernel: GPy.kern.Kern
    noise_variance: float
    models: tuple[_LocalModel, ...]
    num_updates: int

    @property
    def centers(self) -> np.ndarray:
        """[K, d] local model centers."""
        return np.array([model.center for model in self.models])


class LocalGPR(_StreamingRegressor):
    """Local GP regression (Nguyen-Tuong, Peters & Seeger 2009): capped local exact GPs.

    All local models share one stationary kernel, whose hyperparameters are learned by an exact GP on
    the first batch and, if ``refresh_every`` > 0, re-learned (warm-started) every ``refresh_every``
    updates; each fit uses at most ``max_points_per_model`` pairs drawn at random from the data held.
    Pairs are assigned one at a time, in order, to the local model with the largest proximity

        w_k = exp(-1/2 (x - c_k)' W (x - c_k)),   W = diag(1 / lengthscale^2)    (SOLAR-GP eq. 11)

    (computed by :func:`solar_gp.local.partition.log_proximity`, as SolarGP computes it)

    or open a new model centered on x when max_k w_k < ``w_gen``; a center is the mean of the inputs
    its model holds. A model holds at most ``max_points_per_model`` pairs: when a pair would exceed
    the cap, the pair with the least information is dropped, the one (possibly the new pair itself)
    whose input the others explain best, i.e. with the largest diagonal entry of (K + s2 I)^-1, the
    smallest leave-one-out predictive variance (Rasmussen & Williams 2006, eq. 5.12).

    Prediction is the normalised w_k-weighted mixture of the local predictions: mean sum_k p_k mu_k and
    variance sum_k p_k (var_k + (mu_k - mean)^2) (:func:`solar_gp.local.mixture.combine`), with
    p_k = w_k / sum_j w_j over the ``num_nearest`` models of largest w_k (all by default), computed from
    log w_k by :func:`solar_gp.local.mixture.mixture_weights`, so far from every center the nearest
    model dominates instead of 0 / 0. A local GP reverts to its prior mean away from its data, and the
    mixture blends that in: with many small models, a small ``num_nearest`` predicts better.

    :param w_gen: threshold on max_k w_k below which a new local model is opened, in [0, 1]
        (0: a single model).
    :param max_points_per_model: the cap on the pairs held by each local model.
    :param kernel: stationary GPy kernel template with a ``lengthscale``; None for
        ``GPy.kern.RBF(d, ARD=True)``.
    :param max_iters: optimiser iterations per hyperparameter fit.
    :param refresh_every: re-learn the shared hyperparameters every this many updates (0: never).
    :param num_nearest: the number of local models mixed in a prediction; None for all.
    :param noise_variance: initial Gaussian noise variance of the first hyperparameter fit.
    :param seed: seed of the hyperparameter subsample.
    """

    def __init__(
        self,
        w_gen: float = 0.5,
        *,
        max_points_per_model: int = 100,
        kernel: GPy.kern.Kern | None = None,
        max_iters: int = 200,
        refresh_every: int = 0,
        num_nearest: int | None = None,
        noise_variance: float = 1e-2,
        seed: int | None = 0,
    ):
        if kernel is not None and not hasattr(kernel, "lengthscale"):
            raise ValueError("kernel must be stationary with a lengthscale (W of eq. 11 is built from it)")
        super().__init__(kernel=kernel, max_iters=max_iters, noise_variance=noise_variance, seed=seed)
        if not 0.0 <= as_real(w_gen, "w_gen") <= 1.0:
            raise ValueError(f"w_gen must lie in [0, 1], got {w_gen!r}")
        self.w_gen = float(w_gen)
        self.max_points_per_model = as_count(max_points_per_model, "max_points_per_model")
        self.refresh_every = as_count(refresh_every, "refresh_every", minimum=0)
        self.num_nearest = None if num_nearest is None else as_count(num_nearest, "num_nearest")

    @property
    def num_models(self) -> int:
        """K, the number of local models (0 before initialize)."""
        return 0 if self._state is None else len(self._state.models)

    @property
    def num_data(self) -> int:
        """The number of pairs held over all local models."""
        return 0 if self._state is None else sum(model.X.shape[0] for model in self._state.models)

    @property
    def models(self) -> tuple[GPy.models.GPRegression, ...]:
        """The K local GPy models, in the order they were opened."""
        self._require_initialized("models")
        return tuple(model.gp for model in self._state.models)

    @property
    def centers(self) -> np.ndarray:
        """[K, d] local model centers."""
        self._require_initialized("centers")
        return self._state.centers

    @property
    def kernel(self) -> GPy.kern.Kern:
        """The shared kernel (a copy: its hyperparameters as learned)."""
        self._require_initialized("kernel")
        return self._state.kernel.copy()

    def _first_state(self, X, Y, kernel, rng):
        kernel, noise_variance = self._learn_hyperparameters(X, Y, kernel, self.noise_variance, rng)
        return self._assign(_LocalState(kernel, noise_variance, (), num_updates=0), X, Y)

    def _next_state(self, X, Y, rng):
        state = replace(self._state, num_updates=self._state.num_updates + 1)
        if self.refresh_every and state.num_updates % self.refresh_every == 0:
            state = self._refresh(state, rng)
        return self._assign(state, X, Y)

    def _learn_hyperparameters(self, X, Y, kernel, noise_variance, rng):
        """Kernel and noise variance optimised by an exact GP on a random subsample of (X, Y)."""
        rows = rng.permutation(X.shape[0])[: self.max_points_per_model]
        gp = GPy.models.GPRegression(X[rows], Y[rows], kernel=kernel, noise_var=noise_variance)
        train(gp, self.max_iters)
        logger.debug("LocalGPR hyperparameters learned on %d pairs", rows.size)
        return gp.kern.copy(), gp.likelihood.variance.item()

    def _refresh(self, state: _LocalState, rng) -> _LocalState:
        """The state with re-learned hyperparameters and every local GP refitted under them."""
        X = np.vstack([model.X for model in state.models])
        Y = np.vstack([model.Y for model in state.models])
        kernel, noise_variance = self._learn_hyperparameters(
            X, Y, state.kernel.copy(), state.noise_variance, rng
        )
        models = tuple(self._local_model(m.X, m.Y, kernel, noise_variance) for m in state.models)
        return replace(state, kernel=kernel, noise_variance=noise_variance, models=models)

    def _assign(self, state: _LocalState, X, Y) -> _LocalState:
        """The state after assigning the pairs (X, Y), one at a time and in order, to local models."""
        W = _metric(state.kernel, X.shape[1])
        held = [(model.X, model.Y) for model in state.models]
        centers = [model.center for model in state.models]
        touched = set()
        for x, y in zip(X, Y):
            k = self._nearest(x, centers, W)
            if k is None:
                held.append((x[None, :], y[None, :]))
                centers.append(x.copy())
                k = len(held) - 1
                logger.info("LocalGPR opened local model %d at %s", k, x)
            else:
                held[k] = self._capped(np.vstack([held[k][0], x]), np.vstack([held[k][1], y]), state)
                centers[k] = held[k][0].mean(axis=0)
            touched.add(k)
        models = tuple(
            self._local_model(Xk, Yk, state.kernel, state.noise_variance) if k in touched else state.models[k]
            for k, (Xk, Yk) in enumerate(held)
        )
        return replace(state, models=models)

    def _nearest(self, x: np.ndarray, centers: list[np.ndarray], W: np.ndarray) -> int | None:
        """Index of the local model with the largest w_k at x: [d], or None if max_k w_k < w_gen."""
        if not centers:
            return None
        log_w = log_proximity(x[None, :], np.array(centers), W)[0]  # [K]
        k = int(np.argmax(log_w))
        return None if np.exp(log_w[k]) < self.w_gen else k

    def _capped(self, X, Y, state: _LocalState):
        """(X, Y) without its least informative pair if it holds more than max_points_per_model pairs."""
        if X.shape[0] <= self.max_points_per_model:
            return X, Y
        K = state.kernel.K(X) + state.noise_variance * np.eye(X.shape[0])  # a new array: K is cached
        L_inv = linalg.solve_lower(linalg.cholesky(linalg.add_jitter(K), "K + s2 I"), np.eye(X.shape[0]))
        keep = np.arange(X.shape[0]) != np.argmax(np.sum(L_inv**2, axis=0))  # diag((K + s2 I)^-1)
        return X[keep], Y[keep]

    @staticmethod
    def _local_model(X, Y, kernel, noise_variance) -> _LocalModel:
        gp = GPy.models.GPRegression(X, Y, kernel=kernel.copy(), noise_var=noise_variance)
        return _LocalModel(X, Y, X.mean(axis=0), gp)

    def _predict(self, X):
        state = self._state
        log_w = log_proximity(X, state.centers, _metric(state.kernel, X.shape[1]))  # [N, K]
        # Weights proportional to w_k: eq. (17)'s rule with one variance for every model, over the
        # num_nearest models of largest w_k.
        restricted = self.num_nearest is not None
        p = mixture_weights(
            log_w,
            np.ones_like(log_w),
            "top_k" if restricted else "paper",
            top_k=self.num_nearest if restricted else None,
        )
        predictions = [model.gp.predict(X) for model in state.models]
        means = np.stack([mean for mean, _ in predictions])  # [K, N, R]
        variances = np.stack([var for _, var in predictions])  # [K, N, 1]
        return combine(p, means, variances)


def _metric(kernel: GPy.kern.Kern, input_dim: int) -> np.ndarray:
    """[d] the diagonal of the metric W of eq. (11), 1 / lengthscale^2 (one shared lengthscale repeated)."""
    return np.broadcast_to(np.asarray(kernel.lengthscale, dtype=float) ** -2.0, (input_dim,))
