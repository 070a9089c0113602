"""Checks on arrays where data comes in, raising a ``ValueError`` that names the argument and the problem."""

from __future__ import annotations

import numpy as np


def as_matrix(value, name: str, *, columns: int | None = None, allow_empty: bool = False) -> np.ndarray:
    """``value`` as a finite float array of shape [N, columns], or a ``ValueError`` saying what is wrong.

    :param value: array-like, expected 2-D.
    :param name: the argument's name, for the message.
    :param columns: the required number of columns, or None for any.
    :param allow_empty: whether N = 0 rows is acceptable.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a numeric array: {err}") from None
    if array.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (rows x columns), got shape {array.shape}")
    if columns is not None and array.shape[1] != columns:
        plural = "" if columns == 1 else "s"
        raise ValueError(f"{name} must have {columns} column{plural}, got shape {array.shape}")
    if array.shape[0] == 0 and not allow_empty:
        raise ValueError(f"{name} is empty (shape {array.shape}): at least one row is needed")
    if not np.all(np.isfinite(array)):
        bad = int(np.sum(~np.isfinite(array)))
        raise ValueError(f"{name} contains NaN or infinite values ({bad} of them)")
    return array


def as_count(value, name: str, minimum: int = 1) -> int:
    """``value`` as an int, or a ``ValueError`` unless it is an integer (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_choice(value, name: str, choices: tuple) -> None:
    """Raise a ``ValueError`` unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")


def as_real(value, name: str) -> float:
    """``value`` as a float, or a ``ValueError`` unless it is a real number (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number (float), got {value!r}")
    return float(value)


def matching_rows(X: np.ndarray, Y: np.ndarray, x_name: str = "X", y_name: str = "Y") -> None:
    """Raise a ``ValueError`` unless X and Y have the same number of rows."""
    if X.shape[0] != Y.shape[0]:
        raise ValueError(
            f"{x_name} and {y_name} must have the same number of rows, got {X.shape[0]} and {Y.shape[0]}"
        )
