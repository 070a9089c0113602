"""The field's error measures: tracking error, RMSE, nMSE (SMSE), MSLL, and timing summaries.

SOLAR-GP reports the RMSE of the per-step tracking error ``e_t = ||x_t - FK(q_t)||``; the standardised
measures of Rasmussen & Williams (2006, §2.5) let models be compared across outputs and tasks.
Every function raises :class:`ValueError` on empty, mis-shaped or non-finite input.
"""

from __future__ import annotations

import numpy as np

__all__ = ["log_density", "msll", "nmse", "rmse", "timing_summary", "tracking_errors"]


def _finite_array(value, name: str, *, ndim: tuple[int, ...] = (1, 2)) -> np.ndarray:
    """``value`` as a non-empty finite float array of one of the ranks ``ndim``, or ValueError."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a numeric array: {err}") from None
    if array.ndim not in ndim:
        raise ValueError(
            f"{name} must have {' or '.join(map(str, ndim))} dimension(s), got shape {array.shape}"
        )
    if array.size == 0:
        raise ValueError(f"{name} is empty (shape {array.shape})")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or inf")
    return array


def _as_columns(value, name: str) -> np.ndarray:
    """``value`` as an [N, R] array; a 1-D array of N values is one column."""
    array = _finite_array(value, name)
    return array[:, None] if array.ndim == 1 else array


def _same_shape(a: np.ndarray, b: np.ndarray, a_name: str, b_name: str) -> None:
    if a.shape != b.shape:
        raise ValueError(f"{a_name} and {b_name} must have the same shape, got {a.shape} and {b.shape}")


def tracking_errors(targets, reached) -> np.ndarray:
    """Per-step Euclidean tracking error ``||target_t - reached_t||``.

    :param targets: [T, d] commanded positions x_t.
    :param reached: [T, d] positions reached, FK(q_t).
    :returns: [T] error norms.
    """
    targets = _finite_array(targets, "targets", ndim=(2,))
    reached = _finite_array(reached, "reached", ndim=(2,))
    _same_shape(targets, reached, "targets", "reached")
    return np.linalg.norm(targets - reached, axis=1)


def rmse(error) -> float:
    """Root mean square of ``error`` over all its entries: ``sqrt(mean(error ** 2))``.

    Pass the [T] per-step norms of :func:`tracking_errors` for the paper's tracking RMSE. For an
    [N, R] residual array this is the RMSE over all N R entries, which is the per-step norm RMSE
    divided by sqrt(R); pass the row norms instead if the error of a step is its norm.

    :param error: [T] errors or [N, R] residuals.
    """
    error = _finite_array(error, "error")
    return float(np.sqrt(np.mean(error**2)))


def nmse(y_true, y_pred) -> float:
    """Normalised (standardised) mean squared error, nMSE or SMSE (Rasmussen & Williams §2.5).

    Per output column, the mean squared error divided by the variance (1/N) of that column of
    ``y_true``, then averaged over the columns: 1 for predicting the test mean, 0 for a perfect fit.

    :param y_true: [N, R] (or [N]) targets, N >= 2, no constant column.
    :param y_pred: predictions of the same shape.
    """
    y_true = _as_columns(y_true, "y_true")
    y_pred = _as_columns(y_pred, "y_pred")
    _same_shape(y_true, y_pred, "y_true", "y_pred")
    variance = y_true.var(axis=0)
    if np.any(variance == 0.0):
        raise ValueError("y_true has a constant column: its nMSE is undefined")
    return float(np.mean(np.mean((y_true - y_pred) ** 2, axis=0) / variance))


def log_density(y, mean, var) -> np.ndarray:
    """``log N(y; mean, var)``, elementwise (broadcast), without validation: for inner loops.

    :param y: targets; ``mean`` and ``var`` (positive) broadcast against them.
    """
    return -0.5 * np.log(2.0 * np.pi * var) - 0.5 * (y - mean) ** 2 / var


def msll(y_true, mean, var, *, y_train_mean, y_train_var) -> float:
    """Mean standardised log loss (Rasmussen & Williams §2.5); negative is better than the trivial model.

    The negative log predictive density of each target under N(mean, var), minus that under the trivial
    model N(y_train_mean, y_train_var) that predicts the training data's mean and variance, averaged
    over all targets and outputs. ``var`` is the predictive variance of y, the noise included.

    :param y_true: [N, R] (or [N]) targets.
    :param mean: predictive means, the shape of ``y_true``.
    :param var: predictive variances, the shape of ``y_true`` or [N, 1] (one per point); positive.
    :param y_train_mean: the training outputs' mean, a scalar or [R].
    :param y_train_var: the training outputs' variance, a scalar or [R]; positive.
    """
    y_true = _as_columns(y_true, "y_true")
    mean = _as_columns(mean, "mean")
    var = _as_columns(var, "var")
    _same_shape(y_true, mean, "y_true", "mean")
    if var.shape not in (y_true.shape, (y_true.shape[0], 1)):
        raise ValueError(f"var must have shape {y_true.shape} or ({y_true.shape[0]}, 1), got {var.shape}")
    train_mean = _train_moment(y_train_mean, "y_train_mean", y_true.shape[1])
    train_var = _train_moment(y_train_var, "y_train_var", y_true.shape[1])
    if np.any(var <= 0.0):
        raise ValueError("var must be positive")
    if np.any(train_var <= 0.0):
        raise ValueError("y_train_var must be positive")
    loss = log_density(y_true, train_mean, train_var) - log_density(y_true, mean, var)
    return float(np.mean(loss))


def _train_moment(value, name: str, num_outputs: int) -> np.ndarray:
    """A training-set mean or variance as an [R] array (a scalar applies to every output)."""
    array = _finite_array(value, name, ndim=(0, 1))
    if array.ndim == 1 and array.shape[0] != num_outputs:
        raise ValueError(f"{name} must be a scalar or have {num_outputs} entries, got {array.shape[0]}")
    return np.broadcast_to(array, (num_outputs,))


def timing_summary(seconds) -> dict[str, float]:
    """Summary of measured durations (per-step prediction or per-update training times).

    :param seconds: [T] non-negative durations in seconds.
    :returns: ``count``, ``mean``, ``median``, ``p90`` (90th percentile), ``max`` and ``total``, in seconds
        (``count`` as an int).
    """
    seconds = _finite_array(seconds, "seconds", ndim=(1,))
    if np.any(seconds < 0.0):
        raise ValueError("seconds must be non-negative")
    return {
        "count": int(seconds.size),
        "mean": float(np.mean(seconds)),
        "median": float(np.median(seconds)),
        "p90": float(np.percentile(seconds, 90)),
        "max": float(np.max(seconds)),
        "total": float(np.sum(seconds)),
    }
