"""Numerical care for the whole package: the one jitter setting, Cholesky, triangular solves, log-dets.

Every kernel matrix that is factorised anywhere in :mod:`solar_gp` gets ``get_jitter() * I`` added
through :func:`add_jitter`, and is factorised by :func:`cholesky`, which fails with a clear error
naming the matrix rather than returning garbage or escalating the jitter silently.
"""

from __future__ import annotations

import contextlib
import functools
import threading
from collections.abc import Callable, Iterator

import numpy as np
import threadpoolctl
from scipy.linalg import lapack

_DEFAULT_JITTER = 1e-6
_jitter = _DEFAULT_JITTER
_blas_controller: threadpoolctl.ThreadpoolController | None = None
_blas_lock = threading.Lock()
_blas_depth = 0  # nesting depth of single_threaded_blas blocks, over all threads
_blas_limiter: list = []  # the limit set by the outermost block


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


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Context manager running BLAS/LAPACK on one thread; nested uses cost nothing.

    Every matrix here is small (M up to a few hundred): a multi-threaded OpenBLAS spends far longer
    waking threads than computing (a 10 x 10 triangular solve took 0.7 ms threaded on a busy 2-core
    machine, 9 us on one thread), so optimisation runs inside this context. Setting the limit costs
    about a millisecond, so only the outermost of nested blocks (in any thread) sets and restores it.
    """
    global _blas_controller, _blas_depth
    with _blas_lock:
        if _blas_depth == 0:
            if _blas_controller is None:
                _blas_controller = threadpoolctl.ThreadpoolController()
            _blas_limiter.append(_blas_controller.limit(limits=1))
        _blas_depth += 1
    try:
        yield
    finally:
        with _blas_lock:
            _blas_depth -= 1
            if _blas_depth == 0:
                _blas_limiter.pop().restore_original_limits()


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
    K.flat[:: K.shape[0] + 1] += _jitter
    return K


def cholesky(K: np.ndarray, name: str = "matrix") -> np.ndarray:
    """Lower Cholesky factor L of K (K = L L'), raising :class:`NotPositiveDefiniteError` on failure.

    :param K: [M, M] symmetric positive definite matrix (add jitter before, not here).
    :param name: what K is, for the error message.
    """
    if K.shape[0] == 0:
        return np.zeros((0, 0))
    L, info = lapack.dpotrf(K, lower=1, clean=1)
    if info != 0:
        reason = f"leading minor {info} is not positive" if info > 0 else f"LAPACK dpotrf error {info}"
        raise NotPositiveDefiniteError(
            f"{name} ({K.shape[0]}x{K.shape[1]}) is not positive definite at jitter {_jitter:g}: {reason}. "
            "Inducing inputs may be too close together; solar_gp.set_jitter() raises the jitter."
        )
    return L


def _solve_triangular(L: np.ndarray, B: np.ndarray, trans: int) -> np.ndarray:
    """``op(L)^-1 B`` for lower-triangular L [M, M], B [M, K]; op is the transpose when ``trans``.

    LAPACK's dtrtrs directly: these solves run a dozen times per bound evaluation on matrices of a few
    dozen rows, where ``scipy.linalg.solve_triangular``'s argument handling costs more than the solve.
    """
    if L.shape[0] == 0 or B.shape[1] == 0:
        return np.zeros((L.shape[1], B.shape[1]))
    X, info = lapack.dtrtrs(L, B, lower=1, trans=trans)
    if info != 0:
        raise np.linalg.LinAlgError(
            f"triangular solve failed: diagonal entry {info} of the factor is zero"
            if info > 0
            else f"LAPACK dtrtrs error {info}"
        )
    return X


def solve_lower(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L^-1 B`` for lower-triangular L: [M, M], B: [M, K]."""
    return _solve_triangular(L, B, trans=0)


def solve_lower_transpose(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L^-T B`` for lower-triangular L: [M, M], B: [M, K]."""
    return _solve_triangular(L, B, trans=1)


def cho_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``(L L')^-1 B`` from the lower Cholesky factor L: [M, M], B: [M, K]."""
    return solve_lower_transpose(L, solve_lower(L, B))


def inverse_lower(L: np.ndarray) -> np.ndarray:
    """``L^-1`` [M, M] for lower-triangular L [M, M], by a triangular solve against the identity.

    For gradients only. ``(L L')^-1`` is then ``L_inv.T @ L_inv``, exactly symmetric: at a few dozen
    rows the solve and the product together cost less than LAPACK's dpotri.
    """
    return solve_lower(L, np.eye(L.shape[0]))


def logdet_from_cholesky(L: np.ndarray) -> float:
    """``log |L L'|`` from the lower Cholesky factor L."""
    return 2.0 * float(np.log(np.diagonal(L)).sum())


def symmetrize(A: np.ndarray) -> np.ndarray:
    """``(A + A') / 2``: removes the rounding asymmetry of products that are symmetric in exact arithmetic."""
    return 0.5 * (A + A.T)
