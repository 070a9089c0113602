"""``PredictorSnapshot``: a frozen predictor over all local models at once, in batched numpy.

The trainer side builds a snapshot from its K local sparse GPs after each update; the predictor side
calls ``snapshot.predict`` at control rate. A snapshot holds only what prediction needs (centers, the
metric ``W``, inducing inputs, Woodbury vectors and matrices, kernel and noise hyperparameters), as
read-only numpy arrays, so it can be handed to another thread or process atomically.

For each local model k with inducing inputs ``Z_k`` the predictive moments at ``x`` are those of GPy's
``Posterior``::

    mu_k(x) = K(x, Z_k) woodbury_vector_k
    f_k(x)  = max(k(x, x) - K(x, Z_k) woodbury_inv_k K(Z_k, x), VARIANCE_FLOOR)
    v_k(x)  = f_k(x) + noise_k

which are then weighted by a rule of :mod:`solar_gp.local.mixture` (by ``v_k`` or by the latent
``f_k``, the snapshot's ``weighting_variance``; a fallback expert's log proximity raised by
``fallback_offsets[k]`` where local model k is the nearest), each local model's weight shared with the
fallback expert if the snapshot has ``fallback_shares``, and combined; the mixture's mean is shifted by the
snapshot's ``output_offset`` (zeros unless its model centered its outputs).
"""

import threading
from typing import NamedTuple

import GPy
import numpy as np

from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.gp.rbf import RBFParameters, is_plain_rbf
from solar_gp.local.mixture import (
    VARIANCE_FLOOR,
    WEIGHTING_VARIANCES,
    _check_log_proximity,
    _moments,
    _weights,
    check_fallback_offsets,
    check_fallback_shares,
    check_rule,
    fallback_log_proximities,
    shared_weights,
)
from solar_gp.local.partition import _check_metric
from solar_gp.validation import as_matrix, check_choice

_BLOCK_SIZE = 2**16
"""Queries are evaluated in blocks of about this many kernel values, so intermediates stay in cache."""

_STATE = (
    "_centers",
    "_W",
    "_num_inducing",
    "_Z",
    "_woodbury_vector",
    "_woodbury_inv",
    "_noise_variance",
    "_kern_variance",
    "_lengthscale",
    "_kernels",
    "_weighting",
    "_top_k",
    "_weighting_variance",
    "_fallback_log_proximity",
    "_fallback_shares",
    "_fallback_offsets",
    "_output_offset",
)
"""The pickled attributes."""

_DERIVED = ("_log_map", "_log_offset", "_woodbury_stack", "_scratch")
"""Attributes rebuilt from the state: precomputed arrays and the per-thread scratch space."""


class RBFKernels(NamedTuple):
    """The ARD RBF kernels of K models as plain arrays, for :class:`PredictorSnapshot` to build no GPy
    object (what a loaded snapshot does, see docs/file-format.md).
    """

    variance: np.ndarray
    """The kernels' variances, ``[K]``."""
    lengthscale: np.ndarray
    """The kernels' lengthscales, ``[K, d]``."""

    def checked(self, num_models: int, input_dim: int) -> tuple[np.ndarray, np.ndarray]:
        """``(variance, lengthscale)`` as float arrays, checked to be positive, finite and of these sizes."""
        variance = np.array(self.variance, dtype=float)
        lengthscale = np.array(self.lengthscale, dtype=float)
        if variance.shape != (num_models,) or not np.all(np.isfinite(variance) & (variance > 0)):
            raise ValueError(
                f"the RBF variances must be {num_models} positive numbers, got shape {variance.shape}"
            )
        if lengthscale.shape != (num_models, input_dim) or not np.all(
            np.isfinite(lengthscale) & (lengthscale > 0)
        ):
            raise ValueError(
                f"the RBF lengthscales must be [{num_models}, {input_dim}] positive numbers, got shape "
                f"{lengthscale.shape}"
            )
        return variance, lengthscale


class PredictorSnapshot:
    """Immutable local-model predictor evaluating all K sparse GPs with batched numpy.

    Models of different sizes ``M_k`` are padded to ``M = max M_k`` with zero Woodbury entries and zero
    kernel values, so they contribute nothing. When every kernel is a ``GPy.kern.RBF`` (ARD or not, on
    all input dimensions) the snapshot holds numpy arrays only. For any other kernel it keeps copies of
    the GPy kernels and calls them to evaluate ``K(x, Z_k)``: such a snapshot is still immutable and
    picklable but not numpy-only (see :attr:`numpy_only`), and slower. Given :class:`RBFKernels`, the
    RBF hyperparameters as arrays, it builds no GPy object at all.

    ``predict`` on a single query uses per-thread scratch buffers, so one numpy-only snapshot can serve
    several threads; the buffers are not part of the pickled state. GPy kernels cache their results and
    are not thread-safe, so a snapshot that is not numpy-only should be used from one thread at a time.

    :param centers: model centers, ``[K, d]``
    :param W: the diagonal of the metric ``W`` of eq. (11), ``[d]``
    :param Z: inducing inputs of each model, K arrays ``[M_k, d]``
    :param woodbury_vector: K arrays ``[M_k, R]``
    :param woodbury_inv: K arrays ``[M_k, M_k]``
    :param noise_variance: Gaussian likelihood variance of each model, ``[K]``
    :param kernels: the K GPy kernels (read, or copied if not RBF; never kept by reference), or
        :class:`~solar_gp.gp.rbf.RBFParameters` (RBF kernels given by their values), or
        :class:`RBFKernels` (all K as arrays)
    :param weighting: one of :data:`~solar_gp.local.mixture.WEIGHTING_RULES`
    :param top_k: see :func:`~solar_gp.local.mixture.mixture_weights`
    :param weighting_variance: one of :data:`~solar_gp.local.mixture.WEIGHTING_VARIANCES`: whether the
        rule weighs each model by its predictive variance or by that of f alone
    :param fallback_log_proximity: None, or a finite number: then there is one model more than centers,
        the last, a fallback expert whose log proximity is this number at every query
    :param fallback_shares: None, or (with a fallback expert) ``[K]`` numbers in [0, 1]: the share of
        each local model's weight the fallback expert takes
        (:func:`~solar_gp.local.mixture.shared_weights`)
    :param fallback_offsets: None, or (with a fallback expert) ``[K]`` finite numbers: the fallback
        expert's log proximity is raised by ``fallback_offsets[k]`` where local model k is the nearest
    :param output_offset: ``c`` ``[R]`` added to the mixture's mean (None: zeros)
    """

    __slots__ = _STATE + _DERIVED

    def __init__(
        self,
        centers,
        W,
        Z,
        woodbury_vector,
        woodbury_inv,
        noise_variance,
        kernels,
        *,
        weighting="paper",
        top_k=None,
        weighting_variance="predictive",
        fallback_log_proximity=None,
        fallback_shares=None,
        fallback_offsets=None,
        output_offset=None,
    ):
        top_k = check_rule(weighting, top_k)
        check_choice(weighting_variance, "weighting_variance", WEIGHTING_VARIANCES)
        centers = as_matrix(centers, "centers", allow_empty=True)
        input_dim = centers.shape[1]
        if fallback_log_proximity is not None:
            fallback_log_proximity = _check_log_proximity(fallback_log_proximity)
        num_models = centers.shape[0] + (fallback_log_proximity is not None)
        if fallback_shares is not None:
            if fallback_log_proximity is None:
                raise ValueError("fallback_shares need a fallback expert (fallback_log_proximity)")
            fallback_shares = check_fallback_shares(fallback_shares, centers.shape[0])
        if fallback_offsets is not None:
            if fallback_log_proximity is None:
                raise ValueError("fallback_offsets need a fallback expert (fallback_log_proximity)")
            fallback_offsets = check_fallback_offsets(fallback_offsets, centers.shape[0])
        W = _check_metric(W, input_dim)
        Z, woodbury_vector, woodbury_inv = _check_posteriors(
            Z, woodbury_vector, woodbury_inv, num_models, input_dim
        )
        noise_variance = np.array(noise_variance, dtype=float).reshape(-1)
        if noise_variance.shape != (num_models,) or np.any(~(noise_variance > 0)):
            raise ValueError(f"noise_variance must be {num_models} positive numbers")
        num_outputs = woodbury_vector[0].shape[1]
        if output_offset is None:
            output_offset = np.zeros(num_outputs)
        output_offset = np.array(output_offset, dtype=float)
        if output_offset.shape != (num_outputs,) or not np.all(np.isfinite(output_offset)):
            raise ValueError(f"output_offset must be {num_outputs} finite numbers, got {output_offset!r}")
        state = {
            "_centers": centers.copy(),
            "_W": W.copy(),
            "_num_inducing": np.array([z.shape[0] for z in Z]),
            "_Z": _pad(Z, (input_dim,)),
            "_woodbury_vector": _pad(woodbury_vector, (woodbury_vector[0].shape[1],)),
            "_woodbury_inv": _pad(woodbury_inv, (None,)),
            "_noise_variance": noise_variance,
            "_kern_variance": None,
            "_lengthscale": None,
            "_kernels": None,
            "_weighting": weighting,
            "_top_k": top_k,
            "_weighting_variance": weighting_variance,
            "_fallback_log_proximity": fallback_log_proximity,
            "_fallback_shares": fallback_shares,
            "_fallback_offsets": fallback_offsets,
            "_output_offset": output_offset,
        }
        if not isinstance(kernels, RBFKernels):
            kernels = list(kernels)
            if len(kernels) != num_models:
                raise ValueError(f"got {len(kernels)} kernels for {num_models} models")
            if all(_is_plain_rbf(k, input_dim) for k in kernels):
                kernels = RBFKernels(
                    variance=[np.asarray(k.variance).item() for k in kernels],
                    lengthscale=[
                        np.broadcast_to(np.asarray(k.lengthscale, dtype=float), (input_dim,)) for k in kernels
                    ],
                )
        if isinstance(kernels, RBFKernels):
            state["_kern_variance"], state["_lengthscale"] = kernels.checked(num_models, input_dim)
        else:
            state["_kernels"] = tuple(k.copy() for k in kernels)
        self.__setstate__(state)

    @classmethod
    def from_models(
        cls,
        models,
        centers,
        W,
        *,
        weighting="paper",
        top_k=None,
        weighting_variance="predictive",
        output_scale=1.0,
        output_offset=None,
        fallback=None,
        fallback_log_proximity=None,
        fallback_shares=None,
        fallback_offsets=None,
    ):
        """Snapshot of K GPy sparse GP models with Gaussian likelihoods.

        :param models: K models exposing ``Z``, ``kern``, ``likelihood`` and a ``posterior`` with
            ``woodbury_vector`` ``[M_k, R]`` and ``woodbury_inv`` ``[M_k, M_k]`` (e.g.
            ``GPy.models.SparseGPRegression`` or ``OSGPR``), without normalizer or mean function, or
            :class:`~solar_gp.gp.lazy.LazyOSGPR` models (read from their arrays until built)
        :param centers: model centers, ``[K, d]``
        :param W: the diagonal of the metric ``W`` of eq. (11), ``[d]``
        :param weighting: one of :data:`~solar_gp.local.mixture.WEIGHTING_RULES`
        :param top_k: see :func:`~solar_gp.local.mixture.mixture_weights`
        :param weighting_variance: see the constructor
        :param output_scale: ``s``: the models predict ``y / s``; the snapshot predicts ``y``. Its
            kernels and noise variances are multiplied by ``s**2``, so ``K(x, Z)`` is too, and its
            Woodbury vectors divided by ``s`` and Woodbury matrices by ``s**2``: the mean is then
            ``s K(x, Z) a`` and the variance ``s**2`` times the model's
        :param output_offset: ``c`` ``[R]``: the models predict ``(y - c) / s``; None for zeros
        :param fallback: one more model, a fallback expert (see ``fallback_log_proximity``)
        :param fallback_log_proximity: the fallback expert's log proximity at every query
        :param fallback_shares: see the constructor
        :param fallback_offsets: see the constructor
        """
        models = [_predictive(m) for m in list(models) + ([] if fallback is None else [fallback])]
        if not (np.isfinite(output_scale) and output_scale > 0):
            raise ValueError(f"output_scale must be a positive number, got {output_scale!r}")
        s2 = output_scale**2
        return cls(
            centers,
            W,
            Z=[m.Z for m in models],
            woodbury_vector=[m.posterior.woodbury_vector / output_scale for m in models],
            woodbury_inv=[m.posterior.woodbury_inv / s2 for m in models],
            noise_variance=[s2 * m.noise_variance for m in models],
            kernels=[_scaled_kernel(m.kern, s2) for m in models],
            weighting=weighting,
            top_k=top_k,
            weighting_variance=weighting_variance,
            fallback_log_proximity=None if fallback is None else fallback_log_proximity,
            fallback_shares=fallback_shares,
            fallback_offsets=fallback_offsets,
            output_offset=output_offset,
        )

    def predict(self, X):
        """Mixture prediction at the queries.

        :param X: queries, ``[N, d]``
        :returns: ``(mean, var)``, each ``[N, R]``; ``var`` includes the noise variance
        """
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self._centers.shape[1]:
            raise ValueError(f"X must be [N, {self._centers.shape[1]}], got shape {X.shape}")
        if not np.isfinite(X).all():
            raise ValueError("X contains NaN or infinite values")
        if X.shape[0] == 1 and self._kernels is None:
            return self._mixture(*self._local_predictions_one(X[0]))
        mean, var = np.empty((X.shape[0], self.output_dim)), np.empty((X.shape[0], self.output_dim))
        step = max(1, _BLOCK_SIZE // (self._Z.shape[0] * (self._Z.shape[1] + 1)))
        for start in range(0, X.shape[0], step):
            block = slice(start, start + step)
            mean[block], var[block] = self._mixture(*self._local_predictions(X[block]))
        return mean, var

    def _mixture(self, log_w, means, latent):
        """Weights and mixture moments from ``_local_predictions``; ``(mean, var)``, each ``[N, R]``."""
        if self._fallback_offsets is not None:
            log_w = log_w.copy()
            log_w[:, -1] = fallback_log_proximities(
                log_w[:, :-1], self._fallback_log_proximity, self._fallback_offsets
            )
        var = latent + self._noise_variance  # [N, K]
        weighed = latent if self._weighting_variance == "latent" else var
        p = _weights(log_w, weighed, self._weighting, self._top_k)  # [N, K]
        if self._fallback_shares is not None:
            p = shared_weights(p, self._fallback_shares)
        mean, var = _moments(p, means, var[:, :, None])
        mean += self._output_offset
        return mean, var

    def _local_predictions(self, X):
        """``log w`` ``[N, K]``, local means ``[N, K, R]`` and latent variances ``[N, K]`` at X ``[N, d]``."""
        num_models, num_outputs = self._Z.shape[0], self._woodbury_vector.shape[2]
        log_values = self._log_map @ np.concatenate([X.T, X.T * X.T])  # [K + K M, N]
        log_values += self._log_offset[:, None]
        if self._kernels is None:
            Kx = np.exp(log_values[num_models:]).reshape(self._Z.shape[:2] + X.shape[:1])  # [K, M, N]
            Kxx = self._kern_variance[:, None]  # [K, 1]
        else:
            Kx, Kxx = self._kernel_values(X)
        out = self._woodbury_stack @ Kx  # [K, R + M, N]
        var = np.maximum(Kxx - np.vecdot(out[:, num_outputs:], Kx, axis=1), VARIANCE_FLOOR)  # [K, N]
        return log_values[:num_models].T, out[:, :num_outputs].transpose(2, 0, 1), var.T

    def _local_predictions_one(self, x):
        """``_local_predictions`` for one query ``x`` ``[d]`` (RBF kernels), in scratch buffers.

        The same algebra with every intermediate written into preallocated per-thread arrays; the
        returned arrays are views of those buffers, valid until the next call from this thread.
        """
        b = getattr(self._scratch, "buffers", None)
        if b is None:
            b = self._scratch.buffers = _SingleQueryBuffers(self)
        b.u[: x.shape[0]] = x
        np.multiply(x, x, out=b.u_sq)
        np.dot(self._log_map, b.u, out=b.log_values)
        b.log_values += self._log_offset
        np.exp(b.Kx, out=b.Kx)  # from log K(Z_k, x) to K(Z_k, x), [K, M]
        np.matmul(self._woodbury_stack, b.Kx_col, out=b.out)  # [K, R + M, 1]
        np.vecdot(b.WiKx, b.Kx, out=b.var)
        np.subtract(self._kern_variance, b.var, out=b.var)
        np.maximum(b.var, VARIANCE_FLOOR, out=b.var)
        return b.log_w, b.means, b.var_row

    def _kernel_values(self, X):
        """``K(Z_k, X)`` ``[K, M, N]`` (zero on padding) and ``k(x, x)`` ``[K, N]`` from GPy kernels."""
        Kx = np.zeros((self._Z.shape[0], self._Z.shape[1], X.shape[0]))
        for k, (kern, m) in enumerate(zip(self._kernels, self._num_inducing)):
            Kx[k, :m] = kern.K(self._Z[k, :m], X)
        return Kx, np.stack([kern.Kdiag(X) for kern in self._kernels])

    @property
    def centers(self):
        """Model centers, ``[K, d]``."""
        return self._centers

    @property
    def W(self):
        """The diagonal of the metric ``W`` of eq. (11), ``[d]``."""
        return self._W

    @property
    def num_models(self):
        """Number of local models ``K``."""
        return self._centers.shape[0]

    @property
    def input_dim(self):
        """Input dimension ``d``."""
        return self._centers.shape[1]

    @property
    def output_dim(self):
        """Output dimension ``R``."""
        return self._woodbury_vector.shape[2]

    @property
    def num_inducing(self):
        """Number of inducing inputs ``M_k`` of each model, ``[K]``, then of the fallback expert if there is
        one (``[K + 1]``)."""
        return self._num_inducing

    @property
    def weighting(self):
        """The weighting rule."""
        return self._weighting

    @property
    def top_k(self):
        """The number of models the weighting rule combines, or ``None``."""
        return self._top_k

    @property
    def weighting_variance(self):
        """What the rule weighs each model by: ``"predictive"`` or ``"latent"`` variance."""
        return self._weighting_variance

    @property
    def output_offset(self):
        """``c``, ``[R]``, added to every model's mean."""
        return self._output_offset

    @property
    def fallback_shares(self):
        """The share of each local model's weight the fallback expert takes, ``[K]``, or None."""
        return self._fallback_shares

    @property
    def fallback_offsets(self):
        """The fallback expert's log proximity offset where each local model is the nearest, ``[K]``, or
        None."""
        return self._fallback_offsets

    @property
    def numpy_only(self):
        """Whether prediction runs on numpy arrays only (all kernels RBF)."""
        return self._kernels is None

    def save(self, file):
        """Write this snapshot to ``file``, a path or a binary file object (see docs/file-format.md)."""
        from solar_gp.persistence import save

        save(self, file)

    @classmethod
    def load(cls, file):
        """The snapshot saved in ``file`` (a path or a binary file object) by :meth:`save`.

        :raises ValueError: naming the file, if it is truncated, corrupted, of another format version
            or kind, or altered.
        """
        from solar_gp.persistence import load

        return load(file, cls)

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __delattr__(self, name):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __getstate__(self):
        return {name: getattr(self, name) for name in _STATE}

    def __setstate__(self, state):
        for name in _STATE:
            value = state[name]
            if isinstance(value, np.ndarray):
                value = np.array(value)
                value.flags.writeable = False
            object.__setattr__(self, name, value)
        for name, value in self._derive().items():
            object.__setattr__(self, name, value)

    def _derive(self):
        """Arrays precomputed from the state for ``predict``; rebuilt after unpickling.

        ``_log_map`` and ``_log_offset`` give, for ``u = [x, x**2]``, ``log w_k`` (eq. (11)) as rows
        ``0..K-1`` of ``_log_map u + _log_offset`` and, for RBF kernels, ``log k(x, z_km)`` as the
        following ``K M`` rows. ``_woodbury_stack`` is ``[woodbury_vector, woodbury_inv]`` transposed,
        ``[K, R + M, M]``.
        """
        centers, W, Z = self._centers, self._W, self._Z
        # eq. (11): log w_k = (W c_k)' x - 1/2 W' x**2 - 1/2 c_k' W c_k
        rows = [np.hstack([centers * W, np.broadcast_to(-0.5 * W, centers.shape)])]
        offsets = [-0.5 * (centers * centers) @ W]
        if self._fallback_log_proximity is not None:  # the fallback expert: a constant log w
            rows.append(np.zeros((1, 2 * W.shape[0])))
            offsets.append(np.array([self._fallback_log_proximity]))
        if self._kernels is None:
            # RBF: log k(x, z) = log s2 + (z / l**2)' x - 1/2 (1 / l**2)' x**2 - 1/2 z' (z / l**2)
            inv_l2 = np.broadcast_to(self._lengthscale[:, None, :] ** -2.0, Z.shape)  # [K, M, d]
            rows.append(np.concatenate([Z * inv_l2, -0.5 * inv_l2], axis=2).reshape(-1, 2 * Z.shape[2]))
            log_k = np.log(self._kern_variance)[:, None] - 0.5 * np.sum(Z * Z * inv_l2, axis=2)  # [K, M]
            log_k[np.arange(Z.shape[1]) >= self._num_inducing[:, None]] = -np.inf  # padding: k = 0
            offsets.append(log_k.reshape(-1))
        derived = {
            "_log_map": np.concatenate(rows),
            "_log_offset": np.concatenate(offsets),
            "_woodbury_stack": np.concatenate([self._woodbury_vector, self._woodbury_inv], axis=2)
            .transpose(0, 2, 1)
            .copy(),
        }
        for value in derived.values():
            if value is not None:
                value.flags.writeable = False
        derived["_scratch"] = threading.local()
        return derived

    def __repr__(self):
        top_k = "" if self._top_k is None else f", top_k={self._top_k}"
        fallback = "" if self._fallback_log_proximity is None else " + a fallback expert"
        return (
            f"{type(self).__name__}(K={self.num_models} models{fallback}, M={self._num_inducing.tolist()}, "
            f"d={self.input_dim}, R={self.output_dim}, weighting={self._weighting!r}{top_k}, "
            f"weighting_variance={self._weighting_variance!r}, "
            f"numpy_only={self.numpy_only})"
        )


class _SingleQueryBuffers:
    """Scratch arrays for a single-query prediction, and the views of them that the algebra uses."""

    __slots__ = ("Kx", "Kx_col", "WiKx", "log_values", "log_w", "means", "out", "u", "u_sq", "var", "var_row")

    def __init__(self, snapshot):
        num_models, size, input_dim = snapshot._Z.shape
        num_outputs = snapshot._woodbury_vector.shape[2]
        self.u = np.empty(2 * input_dim)  # [x, x**2]
        self.u_sq = self.u[input_dim:]
        self.log_values = np.empty(num_models * (1 + size))  # log_map u + log_offset
        self.log_w = self.log_values[None, :num_models]  # [1, K]
        self.Kx = self.log_values[num_models:].reshape(num_models, size)  # [K, M]
        self.Kx_col = self.Kx[:, :, None]  # [K, M, 1]
        self.out = np.empty((num_models, num_outputs + size, 1))
        self.WiKx = self.out[:, num_outputs:, 0]  # [K, M]
        self.means = self.out[None, :, :num_outputs, 0]  # [1, K, R]
        self.var = np.empty(num_models)
        self.var_row = self.var[None]  # [1, K]


class _Predictive(NamedTuple):
    """What a snapshot reads from one model: Z [M, d], its posterior, noise variance and kernel."""

    Z: np.ndarray
    posterior: object
    noise_variance: float
    kern: object  # a GPy kernel or RBFParameters


def _predictive(m) -> _Predictive:
    """What a snapshot needs of model ``m``, checked: the plain Woodbury form with Gaussian noise."""
    if isinstance(m, LazyOSGPR):
        if m.rbf is not None:
            return _Predictive(m.Z, m.posterior, m.noise_variance, m.rbf)
        m = m.model
    if not isinstance(m.likelihood, GPy.likelihoods.Gaussian) or m.likelihood.variance.size != 1:
        raise ValueError("models must have a GPy Gaussian likelihood with a single noise variance")
    if getattr(m, "normalizer", None) is not None:
        raise ValueError("models with an output normalizer are not supported")
    if getattr(m, "mean_function", None) is not None:
        raise ValueError("models with a mean function are not supported")
    return _Predictive(m.Z, m.posterior, m.likelihood.variance.item(), m.kern)


def _check_posteriors(Z, woodbury_vector, woodbury_inv, num_models, input_dim):
    """Validate the per-model posterior arrays; return them as lists of float arrays."""
    Z = [np.asarray(z, dtype=float) for z in Z]
    woodbury_vector = [np.asarray(v, dtype=float) for v in woodbury_vector]
    woodbury_inv = [np.asarray(a, dtype=float) for a in woodbury_inv]
    if num_models == 0:
        raise ValueError("a snapshot needs at least one model")
    if not len(Z) == len(woodbury_vector) == len(woodbury_inv) == num_models:
        raise ValueError(
            "Z, woodbury_vector and woodbury_inv must hold one array per center, plus one for a fallback"
            f" expert ({num_models} in all)"
        )
    num_outputs = woodbury_vector[0].shape[-1]
    for k, (z, v, a) in enumerate(zip(Z, woodbury_vector, woodbury_inv)):
        m = z.shape[0]
        if z.shape != (m, input_dim) or m == 0:
            raise ValueError(f"Z[{k}] must be [M, {input_dim}] with M >= 1, got shape {z.shape}")
        if v.shape != (m, num_outputs):
            raise ValueError(f"woodbury_vector[{k}] must be [{m}, {num_outputs}], got shape {v.shape}")
        if a.shape != (m, m):
            raise ValueError(f"woodbury_inv[{k}] must be [{m}, {m}], got shape {a.shape}")
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
            raise ValueError(f"the posterior arrays of model {k} must be finite")
    return Z, woodbury_vector, woodbury_inv


def _scaled_kernel(kern, factor):
    """``kern`` itself for ``factor`` 1, else a copy whose covariance is ``factor`` times ``kern``'s."""
    if factor == 1.0:
        return kern
    if isinstance(kern, RBFParameters):
        return kern._replace(variance=factor * kern.variance)
    if type(kern) is GPy.kern.RBF:
        scaled = kern.copy()
        scaled.variance = factor * kern.variance.item()
        return scaled
    return kern.copy() * GPy.kern.Bias(kern.input_dim, variance=factor)


def _is_plain_rbf(kern, input_dim):
    """Whether ``kern`` is RBFParameters or a plain ``GPy.kern.RBF`` on all ``input_dim`` inputs."""
    return isinstance(kern, RBFParameters) or is_plain_rbf(kern, input_dim)


def _pad(arrays, trailing):
    """Stack K arrays ``[M_k, *trailing]`` into ``[K, M, *trailing]`` with zeros, ``M = max M_k``.

    A ``None`` in ``trailing`` is an axis of size ``M_k`` too (as in ``woodbury_inv``).
    """
    size = max(a.shape[0] for a in arrays)
    out = np.zeros((len(arrays), size, *(size if t is None else t for t in trailing)))
    for k, a in enumerate(arrays):
        out[(k, *(slice(0, n) for n in a.shape))] = a
    return out
