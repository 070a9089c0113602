"""Numerical care for the whole package: the one jitter setting, Cholesky, triangular solves, log-dets.

Every kernel matrix that is factorised anywhere in :mod:`solar_gp` gets ``get_jitter() * I`` added
through :func:`add_jitter`, and is factorised by :func:`cholesky`, which fails with a clear error
naming the matrix rather than returning garbage or escalating the jitter silently.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Iterator

import numpy as np
import scipy.linalg
import threadpoolctl

_DEFAULT_JITTER = 1e-6
_jitter = _DEFAULT_JITTER
_blas_controller: threadpoolctl.ThreadpoolController | None = None


class NotPositiveDefiniteError(np.linalg.LinAlgError):
    """A matrix that should be positive definite could not be Cholesky-factorised."""


def get_jitter() -> float:
    """The jitter added to the diagonal of every kernel matrix before it is factorised."""
    return _jitter


def set_jitter(value: float) -> float:
    """Set the package-wide jitter and return the previous value.

    :param value: a finite, non-negative float.
    """
    global _jitter
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"jitter must be a finite, non-negative number, got {value!r}")
    previous, _jitter = _jitter, value
    return previous


@contextlib.contextmanager
def jitter(value: float) -> Iterator[float]:
    """Context manager: use ``value`` as the jitter inside the block, then restore the previous one."""
    previous = set_jitter(value)
    try:
        yield value
    finally:
        set_jitter(previous)


def single_threaded_blas() -> contextlib.AbstractContextManager:
    """Context manager running BLAS/LAPACK on one thread.

    Every matrix here is small (M up to a few hundred): a multi-threaded OpenBLAS spends far longer
    waking threads than computing (a 10 x 10 triangular solve took 0.7 ms threaded on a busy 2-core
    machine, 9 us on one thread), so optimisation runs inside this context.
    """
    global _blas_controller
    if _blas_controller is None:
        _blas_controller = threadpoolctl.ThreadpoolController()
    return _blas_controller.limit(limits=1)


def single_threaded(function: Callable) -> Callable:
    """Decorator: run ``function`` inside :func:`single_threaded_blas`."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with single_threaded_blas():
            return function(*args, **kwargs)

    return wrapper


def add_jitter(K: np.ndarray) -> np.ndarray:
    """``K + jitter * I`` as a new array. K: [M, M]."""
    K = np.array(K, dtype=float, copy=True)
    K[np.diag_indices_from(K)] += _jitter
    return K


def cholesky(K: np.ndarray, name: str = "matrix") -> np.ndarray:
    """Lower Cholesky factor L of K (K = L L'), raising :class:`NotPositiveDefiniteError` on failure.

    :param K: [M, M] symmetric positive definite matrix (add jitter before, not here).
    :param name: what K is, for the error message.
    """
    if K.shape[0] == 0:
        return np.zeros((0, 0))
    try:
        return scipy.linalg.cholesky(K, lower=True, check_finite=False)
    except np.linalg.LinAlgError as err:
        raise NotPositiveDefiniteError(
            f"{name} ({K.shape[0]}x{K.shape[1]}) is not positive definite at jitter {_jitter:g}: {err}. "
            "Inducing inputs may be too close together; solar_gp.set_jitter() raises the jitter."
        ) from None


def solve_lower(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L^-1 B`` for lower-triangular L: [M, M], B: [M, K]."""
    return scipy.linalg.solve_triangular(L, B, lower=True, check_finite=False)


def solve_lower_transpose(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L^-T B`` for lower-triangular L: [M, M], B: [M, K]."""
    return scipy.linalg.solve_triangular(L, B, lower=True, trans="T", check_finite=False)


def cho_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``(L L')^-1 B`` from the lower Cholesky factor L: [M, M], B: [M, K]."""
    return solve_lower_transpose(L, solve_lower(L, B))


def cho_inverse(L: np.ndarray) -> np.ndarray:
    """``(L L')^-1`` as a symmetric [M, M] matrix, from the lower Cholesky factor L (for gradients only)."""
    Linv = solve_lower(L, np.eye(L.shape[0]))
    return Linv.T @ Linv


def logdet_from_cholesky(L: np.ndarray) -> float:
    """``log |L L'|`` from the lower Cholesky factor L."""
    return 2.0 * float(np.sum(np.log(np.diag(L))))


def symmetrize(A: np.ndarray) -> np.ndarray:
    """``(A + A') / 2``: removes the rounding asymmetry of products that are symmetric in exact arithmetic."""
    return 0.5 * (A + A.T)
