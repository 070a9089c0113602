"""Partitioning of the input space into local models: the distance metric of eq. (11) and the w_gen rule.

A local model k is described by its center ``c_k`` (the mean of the inputs assigned to it) and the
number of inputs it has received. A new input joins the model it is closest to under eq. (11) when that
proximity reaches the threshold ``w_gen``; otherwise it opens a new model centered on itself.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..validation import as_count, as_matrix, check_choice

logger = logging.getLogger(__name__)

CAP_POLICIES = ("nearest", "drop")

DROPPED = -1
"""The label :meth:`Partition.assign` gives an input dropped at the cap (``on_cap="drop"``)."""

UNOPENED = -2
"""The label :meth:`Partition.assign` gives an input whose new model had too few inputs to open."""


def log_proximity(X, centers, W):
    """Log of the proximity of eq. (11), ``log w_k = -1/2 (x - c_k)' W (x - c_k)``.

    Working in log space keeps distant points distinguishable: their proximities would all underflow
    to ``0`` in linear space.

    :param X: inputs, ``[N, d]``
    :param centers: model centers, ``[K, d]``
    :param W: the diagonal of the metric ``W`` (``1 / lengthscale**2`` of the base model), ``[d]``
    :returns: log proximities, ``[N, K]``
    """
    X = as_matrix(X, "X", allow_empty=True)
    centers = as_matrix(centers, "centers", columns=X.shape[1], allow_empty=True)
    W = _check_metric(W, X.shape[1])
    diff = X[:, None, :] - centers[None, :, :]  # [N, K, d]
    return -0.5 * (diff * diff) @ W


def proximity(X, centers, W):
    """Proximity of eq. (11), ``w_k = exp(-1/2 (x - c_k)' W (x - c_k))``.

    :param X: inputs, ``[N, d]``
    :param centers: model centers, ``[K, d]``
    :param W: the diagonal of the metric ``W``, ``[d]``
    :returns: proximities in ``[0, 1]``, ``[N, K]``
    """
    return np.exp(log_proximity(X, centers, W))


@dataclass(frozen=True, eq=False)
class Partition:
    """The centers and sizes of the local models; immutable (read-only copies of the arrays given).

    :param centers: model centers, the running means of their inputs, ``[K, d]``
    :param counts: number of inputs assigned to each model, ``[K]``
    """

    centers: np.ndarray
    counts: np.ndarray

    def __post_init__(self):
        centers = np.array(self.centers, dtype=float)
        counts = np.array(self.counts, dtype=np.int64)
        if centers.ndim != 2:
            raise ValueError(f"centers must be [K, d], got shape {centers.shape}")
        if not np.all(np.isfinite(centers)):
            raise ValueError("centers must be finite")
        if counts.shape != (centers.shape[0],):
            raise ValueError(f"counts must have shape ({centers.shape[0]},), got {counts.shape}")
        if np.any(counts < 1):
            raise ValueError("counts must be positive: every model holds at least one input")
        centers.flags.writeable = False
        counts.flags.writeable = False
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "counts", counts)

    @classmethod
    def empty(cls, input_dim):
        """A partition with no models yet.

        :param input_dim: dimension ``d`` of the inputs
        """
        if int(input_dim) != input_dim or input_dim < 1:
            raise ValueError(f"input_dim must be a positive integer, got {input_dim!r}")
        return cls(np.empty((0, int(input_dim))), np.empty(0, dtype=np.int64))

    @property
    def num_models(self):
        """Number of local models ``K``."""
        return self.centers.shape[0]

    @property
    def input_dim(self):
        """Dimension ``d`` of the inputs."""
        return self.centers.shape[1]

    def assign(self, X, W, w_gen, *, max_models=None, on_cap="nearest", min_new_inputs=1):
        """Assign inputs to local models in order, opening models by the w_gen rule.

        Each input joins the model of largest proximity (eq. (11)) if that proximity is at least
        ``w_gen``, and otherwise opens a new model centered on it. After each addition the model's center
        is updated to the running mean of its inputs. ``w_gen = 0`` keeps a single model; ``w_gen = 1``
        opens a model for nearly every input. A new model that ends up with fewer than
        ``min_new_inputs`` of the inputs is not opened: its inputs are left unassigned (label
        ``UNOPENED``), and a later batch may open a model there. ``self`` is left unchanged, so a
        caller can discard the result if training on it fails.

        :param X: inputs in arrival order, ``[N, d]``
        :param W: the diagonal of the metric ``W``, ``[d]``
        :param w_gen: threshold in ``[0, 1]`` on the proximity to the nearest model
        :param max_models: cap on the number of models, ``None`` for no cap
        :param on_cap: what to do with an input that would open a model once the cap is reached:
            ``"nearest"`` (default) assigns it to the nearest model; ``"drop"`` leaves it unassigned
            (label ``-1``) as the published SOLAR-GP code does, and logs a warning with the count
        :param min_new_inputs: fewest inputs of this batch a new model must receive to be opened
        :returns: ``(labels, partition)``: the model index of each input (``-1`` if dropped,
            ``UNOPENED`` if its model was not opened), ``[N]``, and the new partition
        """
        X = as_matrix(X, "X", columns=self.input_dim, allow_empty=True)
        min_new_inputs = as_count(min_new_inputs, "min_new_inputs")
        log_w_gen = _check_threshold(w_gen)
        W = _check_metric(W, self.input_dim)
        cap = _check_cap(max_models, on_cap)

        num_old, num = self.num_models, X.shape[0]
        centers = np.concatenate([self.centers, np.zeros_like(X)])
        counts = np.concatenate([self.counts, np.zeros(num, dtype=np.int64)])
        labels = np.empty(num, dtype=np.intp)
        k_used = num_old
        for i, x in enumerate(X):
            k = self._choose(x, centers[:k_used], W, log_w_gen, k_used >= cap, on_cap)
            if k == k_used:
                k_used += 1
            labels[i] = k
            if k >= 0:
                counts[k] += 1
                centers[k] += (x - centers[k]) / counts[k]

        num_dropped = int(np.count_nonzero(labels == DROPPED))
        kept = np.flatnonzero((np.arange(k_used) < num_old) | (counts[:k_used] >= min_new_inputs))
        if kept.size < k_used:
            index = np.full(k_used, -1, dtype=np.intp)
            index[kept] = np.arange(kept.size)
            labels = np.where(labels < 0, labels, np.where(index[labels] >= 0, index[labels], UNOPENED))
            centers, counts, k_used = centers[kept], counts[kept], kept.size
        if num_dropped:
            logger.warning(
                "dropped %d of %d inputs: the cap of %d local models is reached (on_cap='drop')",
                num_dropped,
                num,
                max_models,
            )
        return labels, Partition(centers[:k_used], counts[:k_used])

    @staticmethod
    def _choose(x, centers, W, log_w_gen, capped, on_cap):
        """Index of the model ``x`` joins: an existing one, ``len(centers)`` for a new one, -1 to drop."""
        if centers.shape[0] == 0:
            return 0
        diff = centers - x
        log_w = -0.5 * (diff * diff) @ W  # [K]
        nearest = int(np.argmax(log_w))
        if log_w[nearest] >= log_w_gen:
            return nearest
        if not capped:
            return centers.shape[0]
        return nearest if on_cap == "nearest" else DROPPED


def _check_metric(W, input_dim):
    W = np.asarray(W, dtype=float)
    if W.shape != (input_dim,):
        raise ValueError(f"W must be the diagonal of the metric, shape ({input_dim},), got {W.shape}")
    if not np.all(np.isfinite(W)) or np.any(W <= 0):
        raise ValueError("W must be finite and positive (W = 1 / lengthscale**2)")
    return W


def _check_threshold(w_gen):
    if not 0.0 <= w_gen <= 1.0:
        raise ValueError(f"w_gen must be in [0, 1], got {w_gen!r}")
    with np.errstate(divide="ignore"):
        return np.log(float(w_gen))


def _check_cap(max_models, on_cap):
    check_choice(on_cap, "on_cap", CAP_POLICIES)
    if max_models is None:
        return np.inf
    if isinstance(max_models, bool) or int(max_models) != max_models or max_models < 1:
        raise ValueError(f"max_models must be a positive integer or None, got {max_models!r}")
    return int(max_models)
