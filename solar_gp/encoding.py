"""Sin/cos encoding of joint angles: the output space the GPs regress.

Angles wrap at +/- pi, so the learner predicts ``[sin q, cos q]`` (two outputs per joint) and recovers
angles with ``atan2``, as the authors' code does (docs/experiments.md, "The learning problem").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["AngleEncoder"]


class AngleEncoder:
    """Map ``n`` joint angles to ``2n`` outputs and back.

    Column order of the encoding: ``[sin q_1, ..., sin q_n, cos q_1, ..., cos q_n]``.

    :param num_joints: number of joints ``n``.
    """

    def __init__(self, num_joints: int) -> None:
        if isinstance(num_joints, bool) or not isinstance(num_joints, (int, np.integer)) or num_joints < 1:
            raise ValueError(f"num_joints must be a positive integer, got {num_joints!r}")
        self.num_joints = int(num_joints)

    @property
    def output_dim(self) -> int:
        """Number of encoded columns, ``2 * num_joints``."""
        return 2 * self.num_joints

    def encode(self, q: ArrayLike) -> NDArray[np.float64]:
        """Encode joint angles.

        :param q: joint angles [rad], ``N x num_joints``.
        :returns: ``N x 2 num_joints`` array ``[sin q, cos q]``.
        """
        q = _as_matrix(q, "q", self.num_joints)
        return np.hstack([np.sin(q), np.cos(q)])

    def decode(self, y: ArrayLike) -> NDArray[np.float64]:
        """Decode ``[sin, cos]`` columns to angles with ``atan2``.

        The pairs need not lie on the unit circle (GP predictions do not), only their direction counts.

        :param y: encoded angles, ``N x 2 num_joints``.
        :returns: joint angles in ``(-pi, pi]``, ``N x num_joints``.
        """
        y = _as_matrix(y, "y", self.output_dim)
        return np.arctan2(y[:, : self.num_joints], y[:, self.num_joints :])

    def __repr__(self) -> str:
        return f"AngleEncoder(num_joints={self.num_joints})"


def _as_matrix(array: ArrayLike, name: str, num_columns: int) -> NDArray[np.float64]:
    array = np.asarray(array, dtype=float)
    if array.ndim != 2 or array.shape[1] != num_columns:
        raise ValueError(f"{name} must have shape (N, {num_columns}), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return array
